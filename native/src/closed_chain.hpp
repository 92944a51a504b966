// A closed chain's controller-side model (closed_chain.cpp, through Pinocchio), as the bindings
// see it: no Pinocchio here. robots.closed_chain.ClosedChainKinematics is its specification.
#pragma once

#include <string>

#include "laws.hpp"

namespace kdhd {

std::unique_ptr<Kinematics> make_closed_chain(const TaskSpace& task, bool gravity, double tol, int max_iter);
// A joint of the tree (parent: the parent joint's index, 0 the world; kind 0 revolute, 1 prismatic,
// 2 free (a free body's)); X_parent_joint: its frame in the parent joint's frame at q = 0; the
// position limits (revolute, prismatic). Returns (the joint's index, its first position's index).
std::pair<int, int> chain_add_joint(Kinematics& k, int parent, int kind, const Vec3& axis, const Eigen::Matrix4d& X_parent_joint,
                                    double lower, double upper);
void chain_add_body(Kinematics& k, int joint, double mass, const Vec3& com, const Mat3& I_com, const Eigen::Matrix4d& X_joint_body);
// A closure between two points, each on a joint at a point of its frame (kind 0 ball, 1 distance).
void chain_add_closure(Kinematics& k, int kind, int joint_a, const Vec3& p_a, int joint_b, const Vec3& p_b, double length);
// The end effector's frame; the actuated joints' first position indices (in the order of q_a);
// the assembled zero configuration (Pinocchio's positions). The model is complete after it.
void chain_finalize(Kinematics& k, int joint, const Eigen::Matrix4d& X_joint_frame, const std::vector<int>& actuated,
                    const VectorXd& q_zero);

}  // namespace kdhd
