// Open-loop replay through the C++ API on the paper scenario: each input line is
// "sigma_x sigma_y sigma_z omega_x omega_y omega_z" (MRP body/LVLH, rad/s); each output line
// is "status dl tau_x tau_y tau_z" with 17 significant digits, so a caller can compare it
// with another implementation bit for bit. Usage: cpp_consumer < measurements.txt
#include <cstdio>
#include <exception>

#include <tsr_rt/controller.hpp>
#include <tsr_rt/tsr_model_layout.h>  // the generated headers are installed under tsr_rt/

static_assert(TSR_NP == tsr_rt::kNp, "generated layout and the C++ headers agree");

int main() {
  try {
    tsr_rt::Controller ctrl(tsr_rt::Params{});
    tsr_rt::Vec3 sigma, omega;
    while (std::scanf("%lf %lf %lf %lf %lf %lf", &sigma(0), &sigma(1), &sigma(2), &omega(0),
                      &omega(1), &omega(2)) == 6) {
      tsr_rt::Vec4 u;
      tsr_rt::StepInfo info;
      const tsr_rt::Status st = ctrl.step(sigma, omega, u, info);
      std::printf("%d %.17g %.17g %.17g %.17g\n", static_cast<int>(st), u(0), u(1), u(2), u(3));
    }
  } catch (const std::exception& e) {  // the constructor is the only call that throws
    std::fprintf(stderr, "cpp_consumer: %s\n", e.what());
    return 1;
  }
  return 0;
}
