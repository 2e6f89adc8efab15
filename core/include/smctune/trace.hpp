#pragma once
// What a closed-loop run records, and its one table of columns: the CSV file of a run, the figures'
// column lookups and the buffers' bookkeeping all come from trace_columns().
#include <cstddef>
#include <string>
#include <vector>

#include "smctune/joint_series.hpp"
#include "smctune/types.hpp"

namespace smctune {

/// One run, sampled at the control instants t_k = k dt. Index k holds the state measured at t_k and
/// the torque held over [t_k, t_k + dt). A failed run is shorter than the reference. Joint series
/// hold the arm's n joints per sample.
struct Trace {
  double dt = 1e-3;
  std::vector<double> t;
  JointSeries q, dq;        ///< plant state [rad, rad/s]
  JointSeries q_d, dq_d;    ///< reference
  JointSeries tau;          ///< applied torque, after saturation [N m]
  JointSeries tau_cmd;      ///< commanded torque, before saturation [N m]
  JointSeries tau_d;        ///< disturbance acting on the plant [N m]
  JointSeries s;            ///< sliding variable (zero for controllers without one)
  std::vector<Vec3> p, p_d;       ///< actual and desired tool point [m]
  /// A non-ideal loop (loop.hpp) also records, per sample, what the controller measured and the
  /// torque acting on the joints just after t_k (after rate limit, latency and actuator lag);
  /// these stay empty for the ideal loop, where they equal q, dq and tau.
  bool real_loop = false;
  JointSeries q_m, dq_m;    ///< measured state [rad, rad/s]
  JointSeries tau_applied;  ///< applied joint torque (without the disturbance) [N m]
  std::size_t size() const { return t.size(); }
  int joints() const { return q.joints(); }  ///< the arm's joints (0 before the first sample)
  void clear();
  /// Room for `n` samples of `joints` joints.
  void reserve(std::size_t n, int joints);
};

/// One column group of a run's time series, as written to CSV: `name` with one numbered component
/// per joint ("q" -> q1..q6 on a 6-joint arm) when `per_joint`, or one column; `value` fills them
/// for sample k.
struct TraceColumn {
  const char* name;
  bool per_joint;
  void (*value)(const Trace& trace, std::size_t k, double* out);
  int width(int joints) const { return per_joint ? joints : 1; }
};
/// t; q, q_d, e = q_d - q, dq, dq_d, tau, tau_cmd, tau_d, s (one per joint each); x, y, z; x_d,
/// y_d, z_d; tool_error = ||p_d - p||; with `real_loop` then q_m, dq_m, tau_applied (per joint).
const std::vector<TraceColumn>& trace_columns(bool real_loop = false);
/// The header names in file order ("t", "q1", ..., "tool_error") for an arm of `joints` joints.
std::vector<std::string> trace_header(bool real_loop = false, int joints = kDof);
/// 1-based position of a column name in the CSV of an arm of `joints` joints (std::invalid_argument
/// if there is none).
int trace_column(const std::string& name, int joints = kDof);
/// The time series as CSV: the header, then one row per sample (10 significant digits).
std::string trace_csv(const Trace& trace);

}  // namespace smctune
