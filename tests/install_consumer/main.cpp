// Uses the installed headers and library: the ring graph's Laplacian spectrum and the
// catalogue's tracker kinds. tests/test_install.sh checks what it prints.
#include <cstdio>

#include "core/catalog.hpp"
#include "core/graph.hpp"

int main() {
  using namespace formation;
  const Eigen::MatrixXd a = make_adjacency(Topology::kRing, 6, false);
  const Eigen::VectorXcd eig = sorted_eigenvalues(laplacian(a));
  std::printf("ring6 lambda_max %.12g\n", eig(eig.size() - 1).real());
  for (const TrackerKind& k : tracker_kinds()) std::printf("tracker %s\n", k.name.c_str());
  return 0;
}
