// The README's first example (placeholder until the controller lands).
#include <pathmpc/pathmpc.hpp>

#include <cstdio>

int main() {
  const pathmpc::SpatialBicycle<double> model(0.32);
  pathmpc::LinearModelSequence<double> seq(3);
  pathmpc::linearise_fixed(model, Eigen::VectorXd::Zero(3).eval(), 0.025,
                           pathmpc::Discretisation::euler, seq);
  std::printf("A0 = [%g %g; %g %g]\n", seq.A[0](0, 0), seq.A[0](0, 1), seq.A[0](1, 0),
              seq.A[0](1, 1));
  return 0;
}
