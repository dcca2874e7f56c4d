#pragma once
/// Communication graph: adjacency, Laplacian, spectrum, connectivity, delay margins.
///
/// Convention: a_ij != 0 means agent i receives agent j's state (j is an in-neighbour of i).
/// L = D - A with d_i = sum_j a_ij (seed 000, section 4A). Agents are numbered 0..n-1.

#include <Eigen/Core>
#include <complex>
#include <string>
#include <vector>

namespace formation {

enum class Topology { kComplete, kRing, kPath, kStar };

/// Parses "complete" | "ring" | "path" | "star"; throws std::invalid_argument otherwise.
Topology parse_topology(const std::string& name);
const char* topology_name(Topology topology);

/// Adjacency of a named topology on n >= 1 agents, unit weights.
/// Undirected: symmetric. Directed: ring and path have agent i hear agent i-1 (mod n for the
/// ring), star has every leaf hear the centre (agent 0), complete is the same as undirected.
Eigen::MatrixXd make_adjacency(Topology topology, int n, bool directed);

/// L = D - A.
Eigen::MatrixXd laplacian(const Eigen::MatrixXd& adjacency);

/// Eigenvalues of a real square matrix, sorted by real part, then imaginary part.
Eigen::VectorXcd sorted_eigenvalues(const Eigen::MatrixXd& m);

bool is_symmetric(const Eigen::MatrixXd& m, double tol = 1e-12);

/// Undirected: the graph is connected. Directed: some agent reaches every other agent along
/// the direction of information flow (a directed spanning tree exists).
bool is_connected(const Eigen::MatrixXd& adjacency);

/// Every agent receives information from the leader, directly (pinning b_i > 0) or through
/// a chain of in-neighbours.
bool leader_reaches_all(const Eigen::MatrixXd& adjacency, const Eigen::VectorXd& pinning);

/// Indices j with a_ij != 0, ascending.
std::vector<int> in_neighbours(const Eigen::MatrixXd& adjacency, int i);

/// Largest eigenvalue of the symmetric matrix L + diag(pinning). Precondition: A symmetric.
double lambda_max_pinned(const Eigen::MatrixXd& adjacency, const Eigen::VectorXd& pinning);

/// Critical uniform delay of symmetric-delay single-integrator consensus,
/// x' = -(L + diag(b)) x(t - tau): tau* = pi / (2 lambda_max(L + diag(b))) (Olfati-Saber and
/// Murray, IEEE TAC 49(9), 2004, Thm. 10, with pinning). Returns +inf when the matrix is zero.
/// Precondition: A symmetric.
double delay_margin_s(const Eigen::MatrixXd& adjacency, const Eigen::VectorXd& pinning);

/// Principal branch W_0 of the Lambert W function, w e^w = x, for complex x (Halley's iteration).
std::complex<double> lambert_w0(std::complex<double> x);

/// Decay (< 0) or growth (> 0) rate, 1/s, of the formation error of symmetric-delay
/// single-integrator consensus x' = -(L + diag(b)) x(t - tau): the largest real part of the
/// characteristic roots s + lambda e^{-s tau} = 0 over the eigenvalues lambda > 0 of
/// L + diag(b) (a zero eigenvalue is the agreement mode, which carries no formation error).
/// For each lambda the rightmost root is s = W_0(-lambda tau) / tau (s = -lambda at tau = 0).
/// Not monotone in tau: it falls while the roots are real and rises once they are complex.
/// Returns -inf when every eigenvalue is zero. Precondition: A symmetric, tau >= 0.
double delay_consensus_growth_rate(const Eigen::MatrixXd& adjacency, const Eigen::VectorXd& pinning,
                                   double tau_s);

}  // namespace formation
