#pragma once
// Differential-drive kinematics, integrated exactly over one step for constant wheel speeds.
// Heading is carried as a unit vector (c, s) = (cos h, sin h) so the step loop needs no
// trigonometry; a rotation by Δ = ω·dt is applied as the precomputed (cos Δ, sin Δ).

#include <cmath>

namespace swarmtune::sim {

struct Pose {
  double x = 0.0, y = 0.0;  // m
  double c = 1.0, s = 0.0;  // heading unit vector
};

struct Twist {
  double v = 0.0;      // m/s, forward speed = (v_left + v_right) / 2
  double omega = 0.0;  // rad/s, = (v_right - v_left) / wheel_base
};

inline Twist wheel_twist(double v_left, double v_right, double wheel_base) {
  return {0.5 * (v_left + v_right), (v_right - v_left) / wheel_base};
}

// Exact pose after dt at constant (v, ω). (rc, rs) = (cos ω·dt, sin ω·dt), passed in so that a
// caller holding a motion for many steps computes them once.
//   ω = 0: straight line, p += v·dt·(c, s).
//   ω ≠ 0: arc of radius v/ω about the instantaneous centre of rotation:
//          p += (v/ω)·(sin(h+Δ) − sin h, cos h − cos(h+Δ)).
inline Pose advance(const Pose& p, double v, double omega, double dt, double rc, double rs) {
  Pose q;
  q.c = p.c * rc - p.s * rs;
  q.s = p.s * rc + p.c * rs;
  if (omega == 0.0) {
    q.x = p.x + v * dt * p.c;
    q.y = p.y + v * dt * p.s;
  } else {
    const double k = v / omega;
    q.x = p.x + k * (q.s - p.s);
    q.y = p.y + k * (p.c - q.c);
  }
  return q;
}

inline Pose advance(const Pose& p, const Twist& t, double dt) {
  const double d = t.omega * dt;
  return advance(p, t.v, t.omega, dt, std::cos(d), std::sin(d));
}

}  // namespace swarmtune::sim
