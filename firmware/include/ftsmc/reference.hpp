// Reference trajectories q_d(t) with analytic first and second derivatives.
#pragma once

#include "ftsmc/math.hpp"

namespace ftsmc {

struct RefSample {
  Vec2 q_rad;
  Vec2 dq_radps;
  Vec2 ddq_radps2;
};

// A small interface so that the control task can follow any trajectory.
// The destructor is protected and non-virtual: references are never deleted
// through this interface, and no operator delete is pulled into the image.
class Reference {
 public:
  virtual RefSample sample(float t_s) const = 0;

 protected:
  ~Reference() = default;
};

// The paper's reference for both joints, taken as printed (docs/paper-reproduction.md, section 1):
//   q_d = -pi/2 + 0.92 (1 - cos(1.26 - t))
//   dq_d = -0.92 sin(1.26 - t)
//   ddq_d = 0.92 cos(1.26 - t)
class PaperReference final : public Reference {
 public:
  RefSample sample(float t_s) const override;
};

// A constant set point (zero velocity and acceleration): holding a pose.
class HoldReference final : public Reference {
 public:
  constexpr explicit HoldReference(const Vec2& q_rad) : q_rad_(q_rad) {}
  RefSample sample(float t_s) const override;

 private:
  Vec2 q_rad_;
};

}  // namespace ftsmc
