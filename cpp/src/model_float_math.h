/* Forced into the generated model's compile by a float build (CMakeLists.txt, -include): the
 * generated code calls sin and cos, the double functions, on casadi_real; here they are the
 * float ones. <math.h> comes first, so the generated file's own #include of it adds nothing
 * and its declarations stay unrenamed. (<tgmath.h> would do it too, but GCC's wants complex
 * long double functions that newlib lacks.) */
#include <math.h>
#define sin(x) sinf(x)
#define cos(x) cosf(x)
