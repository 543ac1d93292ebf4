// The paper's scenario (Section 4, values reconstructed in NOTES.md) as a ControllerConfig:
// the C++ counterpart of Python's Scenario.paper().
#pragma once

#include "tsr_rt/controller.hpp"

namespace tsr_rt {

ControllerConfig paper_config(int N = 2);

}  // namespace tsr_rt
