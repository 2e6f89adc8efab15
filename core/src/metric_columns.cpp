#include "smctune/metric_columns.hpp"

namespace smctune {

const std::vector<MetricColumn>& metric_columns() {
  using M = const Metrics&;
  // name, compare.csv column, scale; table {header, width, precision, scale}; robustness;
  // statistics panel {title, y label}; SI value
  static const std::vector<MetricColumn> columns = {
      {"tool_rms_mm", "tool_rms_mm", 1e3, {"rms[mm]", 8, 3, 1e3}, true, {"RMS", "RMS tool error [mm]"},
       [](M m) { return m.tool_rms; }},
      {"tool_mean_mm", "tool_mean_mm", 1e3, {"mean[mm]", 8, 3, 1e3}, false, {"mean", "mean tool error [mm]"},
       [](M m) { return m.tool_mean; }},
      {"tool_variance_mm2", "tool_variance_mm2", 1e6, {"var[mm2]", 9, 4, 1e6}, false,
       {"variance", "tool error variance [mm^2]"}, [](M m) { return m.tool_variance; }},
      {"tool_max_mm", "tool_max_mm", 1e3, {"max[mm]", 8, 3, 1e3}, true, {"maximum", "maximum tool error [mm]"},
       [](M m) { return m.tool_max; }},
      {"tool_steady_rms_mm", "tool_steady_rms_mm", 1e3, {"steady[mm]", 10, 4, 1e3}, true, {nullptr, nullptr},
       [](M m) { return m.tool_steady_rms; }},
      {"convergence_time_s", "convergence_time_s", 1, {"conv[s]", 7, 3, 1}, true, {nullptr, nullptr},
       [](M m) { return m.tool_convergence_time; }},
      {"torque_variation_Nm_per_s", "torque_variation_Nm_per_s", 1, {"TV[Nm/s]", 9, 1, 1}, true, {nullptr, nullptr},
       [](M m) { return m.chattering.torque_variation_total; }},
      {"hf_power_share", "hf_power_share", 1, {"HF[%]", 6, 2, 100}, true, {nullptr, nullptr},
       [](M m) { return m.chattering.hf_power_share_total; }},
      {"effort_N2m2s", "effort", 1, {"effort", 9, 1, 1}, true, {nullptr, nullptr}, [](M m) { return m.effort_total; }},
      {"saturation_time_s", "saturation_time_s", 1, {"sat[s]", 6, 3, 1}, true, {nullptr, nullptr},
       [](M m) { return m.saturation_time_any; }},
      {"sliding_rms", "sliding_rms", 1, {"s_rms", 7, 4, 1}, false, {nullptr, nullptr},
       [](M m) { return m.sliding_rms_total; }},
  };
  return columns;
}

}  // namespace smctune
