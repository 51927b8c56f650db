// A downstream program built against the installed pathmpc package.
#include <pathmpc/pathmpc.hpp>

#include <cstdio>

int main() {
  const double a = pathmpc::wrap_angle(3.0 * pathmpc::pi<double>());
  std::printf("pathmpc %s, wrap(3 pi) = %.6f\n", pathmpc::kVersionString, a);
  return (a > 3.14 && a < 3.15) ? 0 : 1;
}
