// What the Pinocchio-backed models share (serial.cpp's arms, closed_chain.cpp's closed chains): a
// tree described joint by joint from a Drake plant, its data, the end effector's frame, the task
// and whether gravity is compensated; and Drake's 4 x 4 poses as Pinocchio's SE3.
#pragma once

#include <pinocchio/multibody.hpp>

#include <memory>

#include "laws.hpp"

namespace kdhd {

struct PinocchioTree : Kinematics {
  pinocchio::Model model;
  std::unique_ptr<pinocchio::Data> data;
  pinocchio::FrameIndex frame = 0;  // the end effector
  TaskSpace task;
  bool gravity = true;
};

inline pinocchio::SE3 se3(const Eigen::Matrix4d& T) {
  return pinocchio::SE3(Mat3(T.topLeftCorner<3, 3>()), Vec3(T.topRightCorner<3, 1>()));
}

}  // namespace kdhd
