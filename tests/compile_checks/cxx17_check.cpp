// The umbrella header must compile as C++17 with -Wall -Wextra -Werror.
#include <geomhair/geomhair.hpp>

#if __cplusplus != 201703L
#error "this translation unit must be compiled as C++17"
#endif

int main() { return geomhair::version_string[0] == '\0'; }
