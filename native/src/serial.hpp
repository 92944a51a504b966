// The serial arm's model (serial.cpp, through Pinocchio), as the bindings see it: no Pinocchio here.
#pragma once

#include <string>

#include "laws.hpp"

namespace kdhd {

std::unique_ptr<Kinematics> make_serial_arm(const TaskSpace& task, bool gravity, int nullspace, const VectorXd& K_n,
                                            const VectorXd& D_n, double damping_eps, double damping_max);
// Joints in the order of q (parent: the parent joint's index, 0 the world; kind 0 revolute, 1
// prismatic); X_parent_joint: the joint's frame in its parent joint's frame at q = 0.
int serial_add_joint(Kinematics& k, int parent, int kind, const Vec3& axis, const Eigen::Matrix4d& X_parent_joint,
                     const std::string& name, double armature);
// A body on a joint: its mass, centre of mass and inertia about it in its frame, and its frame in the joint's.
void serial_add_body(Kinematics& k, int joint, double mass, const Vec3& com, const Mat3& I_com, const Eigen::Matrix4d& X_joint_body);
// The end effector's frame (the model is complete after it).
void serial_add_frame(Kinematics& k, int joint, const Eigen::Matrix4d& X_joint_frame, const std::string& name);
void serial_set_posture(Kinematics& k, const VectorXd& q_n);
MatrixXd serial_mass_matrix(Kinematics& k, const VectorXd& q);

}  // namespace kdhd
