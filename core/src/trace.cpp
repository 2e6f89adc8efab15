#include "smctune/trace.hpp"

#include <sstream>
#include <stdexcept>

namespace smctune {
namespace {

/// The stored sample vectors (for clear and reserve); the measured ones only for a real loop.
template <class F>
void for_each_buffer(Trace& tr, F&& f) {
  f(tr.t);
  for (std::vector<Vec6>* v : {&tr.q, &tr.dq, &tr.q_d, &tr.dq_d, &tr.tau, &tr.tau_cmd, &tr.tau_d, &tr.s}) f(*v);
  if (tr.real_loop)
    for (std::vector<Vec6>* v : {&tr.q_m, &tr.dq_m, &tr.tau_applied}) f(*v);
  f(tr.p);
  f(tr.p_d);
}

template <std::vector<Vec6> Trace::*member>
void joints(const Trace& tr, std::size_t k, double* out) {
  for (int i = 0; i < kDof; ++i) out[i] = (tr.*member)[k][i];
}
template <std::vector<Vec3> Trace::*member, int axis>
void axis_of(const Trace& tr, std::size_t k, double* out) {
  *out = (tr.*member)[k][axis];
}

}  // namespace

void Trace::clear() {
  real_loop = true;  // every buffer
  for_each_buffer(*this, [](auto& v) { v.clear(); });
  real_loop = false;
}

void Trace::reserve(std::size_t n) {
  for_each_buffer(*this, [n](auto& v) { v.reserve(n); });
}

const std::vector<TraceColumn>& trace_columns(bool real_loop) {
  static const std::vector<TraceColumn> ideal = {
      {"t", 1, [](const Trace& tr, std::size_t k, double* out) { *out = tr.t[k]; }},
      {"q", kDof, &joints<&Trace::q>},
      {"q_d", kDof, &joints<&Trace::q_d>},
      {"e", kDof,
       [](const Trace& tr, std::size_t k, double* out) {
         for (int i = 0; i < kDof; ++i) out[i] = tr.q_d[k][i] - tr.q[k][i];
       }},
      {"dq", kDof, &joints<&Trace::dq>},
      {"dq_d", kDof, &joints<&Trace::dq_d>},
      {"tau", kDof, &joints<&Trace::tau>},
      {"tau_cmd", kDof, &joints<&Trace::tau_cmd>},
      {"tau_d", kDof, &joints<&Trace::tau_d>},
      {"s", kDof, &joints<&Trace::s>},
      {"x", 1, &axis_of<&Trace::p, 0>},
      {"y", 1, &axis_of<&Trace::p, 1>},
      {"z", 1, &axis_of<&Trace::p, 2>},
      {"x_d", 1, &axis_of<&Trace::p_d, 0>},
      {"y_d", 1, &axis_of<&Trace::p_d, 1>},
      {"z_d", 1, &axis_of<&Trace::p_d, 2>},
      {"tool_error", 1, [](const Trace& tr, std::size_t k, double* out) { *out = (tr.p_d[k] - tr.p[k]).norm(); }},
  };
  static const std::vector<TraceColumn> real = [] {
    std::vector<TraceColumn> columns = ideal;
    columns.push_back({"q_m", kDof, &joints<&Trace::q_m>});
    columns.push_back({"dq_m", kDof, &joints<&Trace::dq_m>});
    columns.push_back({"tau_applied", kDof, &joints<&Trace::tau_applied>});
    return columns;
  }();
  return real_loop ? real : ideal;
}

std::vector<std::string> trace_header(bool real_loop) {
  std::vector<std::string> names;
  for (const TraceColumn& c : trace_columns(real_loop))
    for (int i = 1; i <= c.width; ++i) names.push_back(c.width == 1 ? c.name : c.name + std::to_string(i));
  return names;
}

int trace_column(const std::string& name) {
  const std::vector<std::string> header = trace_header();
  for (std::size_t k = 0; k < header.size(); ++k)
    if (header[k] == name) return static_cast<int>(k) + 1;
  throw std::invalid_argument("trace_column: no column " + name);
}

std::string trace_csv(const Trace& tr) {
  std::ostringstream os;
  os.precision(10);
  const std::vector<std::string> header = trace_header(tr.real_loop);
  for (std::size_t i = 0; i < header.size(); ++i) os << (i ? "," : "") << header[i];
  os << '\n';
  double values[kDof];
  for (std::size_t k = 0; k < tr.size(); ++k) {
    bool first = true;
    for (const TraceColumn& c : trace_columns(tr.real_loop)) {
      c.value(tr, k, values);
      for (int i = 0; i < c.width; ++i) {
        os << (first ? "" : ",") << values[i];
        first = false;
      }
    }
    os << '\n';
  }
  return os.str();
}

}  // namespace smctune
