#include "tsr_rt/paper.hpp"

#include <cmath>

namespace tsr_rt {

ControllerConfig paper_config(int N) {
  ControllerConfig c;
  const double deg = std::acos(-1.0) / 180.0;
  c.model.J = Vec3(1500.0, 2000.0, 3000.0).asDiagonal();
  c.model.C = Vec3(2.0, 0.0, 0.577);
  c.model.alpha = 2.0 * deg;
  c.model.beta = 2.0 * deg;
  c.model.l0 = 1.7;
  c.model.T = Vec3(0.0, 75.0, 0.0);
  // The paper's reported equilibrium, Euler 1-2-3 [-13.48, -5.78, 49.11] deg, as an MRP
  // (Scenario.paper().sigma_eq to full double precision).
  c.model.sigma_eq = Vec3(-0.06707575127298279, 0.0016679625692543182, 0.21980244429055765);
  c.model.dT = 0.1;
  c.model.m = 5;
  c.N = N;
  Vec6 q;
  q << 1.2e4, 1.5e4, 1e4, 2500.0, 2500.0, 2500.0;
  c.Q = q.asDiagonal();
  c.R = Vec4(5.0, 1e-3, 1e-3, 1e-3).asDiagonal();
  c.u_min = Vec4(0.0, -15.0, -15.0, -15.0);
  c.u_max = Vec4(1.0, 15.0, 15.0, 15.0);
  return c;
}

}  // namespace tsr_rt
