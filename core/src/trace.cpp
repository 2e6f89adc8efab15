#include "smctune/trace.hpp"

#include <sstream>
#include <stdexcept>

namespace smctune {
namespace {

/// The stored sample vectors (for clear and reserve); the measured ones only for a real loop.
template <class F, class G>
void for_each_buffer(Trace& tr, F&& f, G&& joint_series) {
  f(tr.t);
  for (JointSeries* v : {&tr.q, &tr.dq, &tr.q_d, &tr.dq_d, &tr.tau, &tr.tau_cmd, &tr.tau_d, &tr.s}) joint_series(*v);
  if (tr.real_loop)
    for (JointSeries* v : {&tr.q_m, &tr.dq_m, &tr.tau_applied}) joint_series(*v);
  f(tr.p);
  f(tr.p_d);
}

template <JointSeries Trace::*member>
void joints(const Trace& tr, std::size_t k, double* out) {
  const auto v = (tr.*member)[k];
  for (int i = 0; i < v.size(); ++i) out[i] = v[i];
}
template <std::vector<Vec3> Trace::*member, int axis>
void axis_of(const Trace& tr, std::size_t k, double* out) {
  *out = (tr.*member)[k][axis];
}

}  // namespace

void Trace::clear() {
  real_loop = true;  // every buffer
  const auto empty = [](auto& v) { v.clear(); };
  for_each_buffer(*this, empty, empty);
  real_loop = false;
}

void Trace::reserve(std::size_t n, int joints) {
  for_each_buffer(*this, [n](auto& v) { v.reserve(n); }, [n, joints](JointSeries& v) { v.reserve(n, joints); });
}

const std::vector<TraceColumn>& trace_columns(bool real_loop) {
  static const std::vector<TraceColumn> ideal = {
      {"t", false, [](const Trace& tr, std::size_t k, double* out) { *out = tr.t[k]; }},
      {"q", true, &joints<&Trace::q>},
      {"q_d", true, &joints<&Trace::q_d>},
      {"e", true,
       [](const Trace& tr, std::size_t k, double* out) {
         for (int i = 0; i < tr.joints(); ++i) out[i] = tr.q_d[k][i] - tr.q[k][i];
       }},
      {"dq", true, &joints<&Trace::dq>},
      {"dq_d", true, &joints<&Trace::dq_d>},
      {"tau", true, &joints<&Trace::tau>},
      {"tau_cmd", true, &joints<&Trace::tau_cmd>},
      {"tau_d", true, &joints<&Trace::tau_d>},
      {"s", true, &joints<&Trace::s>},
      {"x", false, &axis_of<&Trace::p, 0>},
      {"y", false, &axis_of<&Trace::p, 1>},
      {"z", false, &axis_of<&Trace::p, 2>},
      {"x_d", false, &axis_of<&Trace::p_d, 0>},
      {"y_d", false, &axis_of<&Trace::p_d, 1>},
      {"z_d", false, &axis_of<&Trace::p_d, 2>},
      {"tool_error", false, [](const Trace& tr, std::size_t k, double* out) { *out = (tr.p_d[k] - tr.p[k]).norm(); }},
  };
  static const std::vector<TraceColumn> real = [] {
    std::vector<TraceColumn> columns = ideal;
    columns.push_back({"q_m", true, &joints<&Trace::q_m>});
    columns.push_back({"dq_m", true, &joints<&Trace::dq_m>});
    columns.push_back({"tau_applied", true, &joints<&Trace::tau_applied>});
    return columns;
  }();
  return real_loop ? real : ideal;
}

std::vector<std::string> trace_header(bool real_loop, int joints) {
  std::vector<std::string> names;
  for (const TraceColumn& c : trace_columns(real_loop))
    for (int i = 1; i <= c.width(joints); ++i) names.push_back(c.per_joint ? c.name + std::to_string(i) : c.name);
  return names;
}

int trace_column(const std::string& name, int joints) {
  const std::vector<std::string> header = trace_header(false, joints);
  for (std::size_t k = 0; k < header.size(); ++k)
    if (header[k] == name) return static_cast<int>(k) + 1;
  throw std::invalid_argument("trace_column: no column " + name);
}

std::string trace_csv(const Trace& tr) {
  std::ostringstream os;
  os.precision(10);
  const int joints = tr.joints() > 0 ? tr.joints() : kDof;
  const std::vector<std::string> header = trace_header(tr.real_loop, joints);
  for (std::size_t i = 0; i < header.size(); ++i) os << (i ? "," : "") << header[i];
  os << '\n';
  double values[kMaxJoints];
  for (std::size_t k = 0; k < tr.size(); ++k) {
    bool first = true;
    for (const TraceColumn& c : trace_columns(tr.real_loop)) {
      c.value(tr, k, values);
      for (int i = 0; i < c.width(joints); ++i) {
        os << (first ? "" : ",") << values[i];
        first = false;
      }
    }
    os << '\n';
  }
  return os.str();
}

}  // namespace smctune
