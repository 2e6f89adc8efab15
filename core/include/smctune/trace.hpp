#pragma once
// What a closed-loop run records, and its one table of columns: the CSV file of a run, the figures'
// column lookups and the buffers' bookkeeping all come from trace_columns().
#include <cstddef>
#include <string>
#include <vector>

#include "smctune/types.hpp"

namespace smctune {

/// One run, sampled at the control instants t_k = k dt. Index k holds the state measured at t_k and
/// the torque held over [t_k, t_k + dt). A failed run is shorter than the reference.
struct Trace {
  double dt = 1e-3;
  std::vector<double> t;
  std::vector<Vec6> q, dq;        ///< plant state [rad, rad/s]
  std::vector<Vec6> q_d, dq_d;    ///< reference
  std::vector<Vec6> tau;          ///< applied torque, after saturation [N m]
  std::vector<Vec6> tau_cmd;      ///< commanded torque, before saturation [N m]
  std::vector<Vec6> tau_d;        ///< disturbance acting on the plant [N m]
  std::vector<Vec6> s;            ///< sliding variable (zero for controllers without one)
  std::vector<Vec3> p, p_d;       ///< actual and desired tool point [m]
  /// A non-ideal loop (loop.hpp) also records, per sample, what the controller measured and the
  /// torque acting on the joints just after t_k (after rate limit, latency and actuator lag);
  /// these stay empty for the ideal loop, where they equal q, dq and tau.
  bool real_loop = false;
  std::vector<Vec6> q_m, dq_m;    ///< measured state [rad, rad/s]
  std::vector<Vec6> tau_applied;  ///< applied joint torque (without the disturbance) [N m]
  std::size_t size() const { return t.size(); }
  void clear();
  void reserve(std::size_t n);
};

/// One column group of a run's time series, as written to CSV: `name` with `width` numbered
/// components ("q" -> q1..q6), or one column when width is 1; `value` fills them for sample k.
struct TraceColumn {
  const char* name;
  int width;
  void (*value)(const Trace& trace, std::size_t k, double* out);
};
/// t; q, q_d, e = q_d - q, dq, dq_d, tau, tau_cmd, tau_d, s (6 each); x, y, z; x_d, y_d, z_d;
/// tool_error = ||p_d - p||; with `real_loop` then q_m, dq_m, tau_applied (6 each).
const std::vector<TraceColumn>& trace_columns(bool real_loop = false);
/// The header names in file order ("t", "q1", ..., "tool_error").
std::vector<std::string> trace_header(bool real_loop = false);
/// 1-based position of a column name in the CSV (std::invalid_argument if there is none).
int trace_column(const std::string& name);
/// The time series as CSV: the header, then one row per sample (10 significant digits).
std::string trace_csv(const Trace& trace);

}  // namespace smctune
