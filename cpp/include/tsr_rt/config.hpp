// What the build that compiles this header offers: C++ exceptions or not.
//
// The controller itself never throws (status codes and refusals). Exceptions only carry the
// hosted conveniences: the C++ constructors that validate and throw, and those that own a
// heap block. A build with -fno-exceptions (TSR_RT_FREESTANDING, the flight targets) has the
// non-throwing ones only: Controller::create_in and the constructors from ValidParams.
#pragma once

#if defined(__cpp_exceptions) || defined(__EXCEPTIONS)
#define TSR_RT_EXCEPTIONS 1
#else
#define TSR_RT_EXCEPTIONS 0
#endif
