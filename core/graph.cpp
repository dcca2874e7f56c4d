#include "core/graph.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/types.hpp"

namespace formation {
namespace {

void require_square(const Eigen::MatrixXd& m, const char* what) {
  if (m.rows() != m.cols() || m.rows() == 0) {
    throw std::invalid_argument(std::string(what) + ": expected a non-empty square matrix, got " +
                                std::to_string(m.rows()) + "x" + std::to_string(m.cols()));
  }
}

void require_pinning(const Eigen::MatrixXd& adjacency, const Eigen::VectorXd& pinning,
                     const char* what) {
  if (pinning.size() != adjacency.rows()) {
    throw std::invalid_argument(std::string(what) + ": pinning has " +
                                std::to_string(pinning.size()) + " entries for " +
                                std::to_string(adjacency.rows()) + " agents");
  }
  for (Eigen::Index i = 0; i < pinning.size(); ++i) {
    if (!std::isfinite(pinning(i)) || pinning(i) < 0.0) {
      throw std::invalid_argument(std::string(what) + ": pinning b_" + std::to_string(i) + " = " +
                                  std::to_string(pinning(i)) + " must be finite and >= 0");
    }
  }
}

// Agents reached from the initially marked ones when information flows j -> i for a_ij != 0.
std::vector<bool> flood(const Eigen::MatrixXd& adjacency, std::vector<bool> reached) {
  const Eigen::Index n = adjacency.rows();
  std::vector<Eigen::Index> frontier;
  for (Eigen::Index j = 0; j < n; ++j) {
    if (reached[j]) frontier.push_back(j);
  }
  while (!frontier.empty()) {
    const Eigen::Index j = frontier.back();
    frontier.pop_back();
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!reached[i] && adjacency(i, j) != 0.0) {
        reached[i] = true;
        frontier.push_back(i);
      }
    }
  }
  return reached;
}

bool all_of(const std::vector<bool>& flags) {
  return std::all_of(flags.begin(), flags.end(), [](bool f) { return f; });
}

Eigen::MatrixXd pinned_laplacian(const Eigen::MatrixXd& adjacency, const Eigen::VectorXd& pinning,
                                 const char* what) {
  require_square(adjacency, what);
  if (!is_symmetric(adjacency)) {
    throw std::invalid_argument(std::string(what) + ": the adjacency matrix is not symmetric");
  }
  require_pinning(adjacency, pinning, what);
  Eigen::MatrixXd m = laplacian(adjacency);
  m.diagonal() += pinning;
  return m;
}

}  // namespace

Topology parse_topology(const std::string& name) {
  if (name == "complete") return Topology::kComplete;
  if (name == "ring") return Topology::kRing;
  if (name == "path") return Topology::kPath;
  if (name == "star") return Topology::kStar;
  throw std::invalid_argument("unknown topology '" + name +
                              "' (expected complete | ring | path | star)");
}

const char* topology_name(Topology topology) {
  switch (topology) {
    case Topology::kComplete:
      return "complete";
    case Topology::kRing:
      return "ring";
    case Topology::kPath:
      return "path";
    case Topology::kStar:
      return "star";
  }
  return "unknown";
}

Eigen::MatrixXd make_adjacency(Topology topology, int n, bool directed) {
  if (n < 1) {
    throw std::invalid_argument("make_adjacency: n = " + std::to_string(n) + " must be >= 1");
  }
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  // Each edge is listed as (receiver i, sender j); undirected graphs add the reverse too.
  auto connect = [&](int i, int j) {
    if (i == j) return;
    a(i, j) = 1.0;
    if (!directed) a(j, i) = 1.0;
  };
  switch (topology) {
    case Topology::kComplete:
      a.setOnes();
      a.diagonal().setZero();
      break;
    case Topology::kRing:
      // Assignment (not accumulation) keeps the n = 2 ring a single unit-weight edge.
      for (int i = 0; i < n; ++i) connect(i, (i + n - 1) % n);
      break;
    case Topology::kPath:
      for (int i = 1; i < n; ++i) connect(i, i - 1);
      break;
    case Topology::kStar:
      for (int i = 1; i < n; ++i) connect(i, 0);
      break;
    default:
      throw std::invalid_argument("make_adjacency: unknown topology " +
                                  std::to_string(static_cast<int>(topology)));
  }
  return a;
}

Eigen::MatrixXd laplacian(const Eigen::MatrixXd& adjacency) {
  require_square(adjacency, "laplacian");
  Eigen::MatrixXd l = -adjacency;
  l.diagonal() += adjacency.rowwise().sum();
  return l;
}

Eigen::VectorXcd sorted_eigenvalues(const Eigen::MatrixXd& m) {
  require_square(m, "sorted_eigenvalues");
  Eigen::VectorXcd values;
  if (is_symmetric(m)) {
    // The symmetric solver returns exactly real values and is more accurate.
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(m, Eigen::EigenvaluesOnly);
    values = solver.eigenvalues().cast<std::complex<double>>();
  } else {
    Eigen::EigenSolver<Eigen::MatrixXd> solver(m, false);
    values = solver.eigenvalues();
  }
  std::sort(values.begin(), values.end(),
            [](const std::complex<double>& x, const std::complex<double>& y) {
              if (x.real() != y.real()) return x.real() < y.real();
              return x.imag() < y.imag();
            });
  return values;
}

bool is_symmetric(const Eigen::MatrixXd& m, double tol) {
  if (m.rows() != m.cols()) return false;
  if (m.size() == 0) return true;
  return (m - m.transpose()).cwiseAbs().maxCoeff() <= tol;
}

bool is_connected(const Eigen::MatrixXd& adjacency) {
  require_square(adjacency, "is_connected");
  const Eigen::Index n = adjacency.rows();
  // Trying every root covers the directed case; for undirected graphs root 0 already decides.
  for (Eigen::Index root = 0; root < n; ++root) {
    std::vector<bool> start(static_cast<std::size_t>(n), false);
    start[root] = true;
    if (all_of(flood(adjacency, std::move(start)))) return true;
  }
  return false;
}

bool leader_reaches_all(const Eigen::MatrixXd& adjacency, const Eigen::VectorXd& pinning) {
  require_square(adjacency, "leader_reaches_all");
  require_pinning(adjacency, pinning, "leader_reaches_all");
  std::vector<bool> start(static_cast<std::size_t>(adjacency.rows()), false);
  for (Eigen::Index i = 0; i < pinning.size(); ++i) start[i] = pinning(i) > 0.0;
  return all_of(flood(adjacency, std::move(start)));
}

std::vector<int> in_neighbours(const Eigen::MatrixXd& adjacency, int i) {
  require_square(adjacency, "in_neighbours");
  if (i < 0 || i >= adjacency.rows()) {
    throw std::invalid_argument("in_neighbours: agent " + std::to_string(i) + " out of range [0, " +
                                std::to_string(adjacency.rows()) + ")");
  }
  std::vector<int> result;
  for (Eigen::Index j = 0; j < adjacency.cols(); ++j) {
    if (adjacency(i, j) != 0.0) result.push_back(static_cast<int>(j));
  }
  return result;
}

double lambda_max_pinned(const Eigen::MatrixXd& adjacency, const Eigen::VectorXd& pinning) {
  const Eigen::MatrixXd m = pinned_laplacian(adjacency, pinning, "lambda_max_pinned");
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(m, Eigen::EigenvaluesOnly);
  return solver.eigenvalues().maxCoeff();
}

double delay_margin_s(const Eigen::MatrixXd& adjacency, const Eigen::VectorXd& pinning) {
  const Eigen::MatrixXd m = pinned_laplacian(adjacency, pinning, "delay_margin_s");
  // L + diag(b) is positive semidefinite, so lambda_max = 0 only for the zero matrix; testing
  // the matrix avoids dividing by a rounding residue.
  if (m.isZero(0.0)) return std::numeric_limits<double>::infinity();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(m, Eigen::EigenvaluesOnly);
  return kPi / (2.0 * solver.eigenvalues().maxCoeff());
}

std::complex<double> lambert_w0(std::complex<double> x) {
  using C = std::complex<double>;
  if (x == C(0.0)) return C(0.0);
  // Start near the branch point -1/e from its series, elsewhere from the asymptotic expansion
  // (Corless et al., Adv. Comput. Math. 5, 1996, eq. 4.20 and 4.22), between them from
  // log(1 + x), then Halley's iteration (at most 5 steps to 1e-15 on -1000 <= x <= 5 and
  // |Re x|, |Im x| <= 5, checked against scipy.special.lambertw).
  const double e = std::exp(1.0);
  C w;
  if (std::abs(x + 1.0 / e) <= 1.0) {
    const C p = std::sqrt(2.0 * (e * x + 1.0));
    w = -1.0 + p - p * p / 3.0 + 11.0 / 72.0 * p * p * p;
  } else if (std::abs(x) < 3.0) {
    w = std::log(1.0 + x);
  } else {
    const C l1 = std::log(x);
    w = l1 - std::log(l1);
  }
  for (int k = 0; k < 100; ++k) {
    const C ew = std::exp(w);
    const C f = w * ew - x;
    const C step = f / (ew * (w + 1.0) - (w + 2.0) * f / (2.0 * w + 2.0));
    w -= step;
    if (std::abs(step) <= 1e-15 * (1.0 + std::abs(w))) break;
  }
  return w;
}

double delay_consensus_growth_rate(const Eigen::MatrixXd& adjacency, const Eigen::VectorXd& pinning,
                                   double tau_s) {
  if (!(tau_s >= 0.0)) throw std::invalid_argument("delay_consensus_growth_rate: tau must be >= 0");
  const Eigen::MatrixXd m = pinned_laplacian(adjacency, pinning, "delay_consensus_growth_rate");
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(m, Eigen::EigenvaluesOnly);
  const Eigen::VectorXd lambdas = solver.eigenvalues();
  const double zero = 1e-9 * std::max(1.0, lambdas.cwiseAbs().maxCoeff());
  double rate = -std::numeric_limits<double>::infinity();
  for (const double lambda : lambdas) {
    if (lambda <= zero) continue;
    const double s = tau_s == 0.0 ? -lambda : lambert_w0(-lambda * tau_s).real() / tau_s;
    rate = std::max(rate, s);
  }
  return rate;
}

}  // namespace formation
