#pragma once
/// Communication graph: adjacency, Laplacian, spectrum, connectivity, delay margins.
///
/// Convention: a_ij != 0 means agent i receives agent j's state (j is an in-neighbour of i).
/// L = D - A with d_i = sum_j a_ij (seed 000, section 4A). Agents are numbered 0..n-1.

#include <Eigen/Core>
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

}  // namespace formation
