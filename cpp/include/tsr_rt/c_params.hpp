// tsr_rt_params (C, row-major arrays, int flags) to tsr_rt::Params (C++) and back, field by
// field from the schema's field list. For C++ code that takes parameters from C callers.
#pragma once

#include "tsr_rt/tsr_rt.h"
#include "tsr_rt/types.hpp"

namespace tsr_rt {

// c (in): C parameters (struct_size and layout are not checked here; tsr_rt_create does).
Params from_c_params(const tsr_rt_params& c) noexcept;
// p (in): C++ parameters; c (out): every field written, struct_size and layout set.
void to_c_params(const Params& p, tsr_rt_params* c) noexcept;

}  // namespace tsr_rt
