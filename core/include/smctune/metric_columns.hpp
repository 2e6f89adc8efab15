#pragma once
// The scalar metrics of a run as the result tables show them, and their one table of columns (as
// trace_columns() is for a run's time series): compare's table and CSV, the robustness summaries
// and compare's tool-error figure all take their names, units and values from metric_columns().
#include <vector>

#include "smctune/metrics.hpp"

namespace smctune {

/// One scalar of `Metrics` as a column, in the unit its name gives: `scale` times the SI value.
struct MetricColumn {
  const char* name;  ///< with its unit ("tool_rms_mm"): the robustness results' key and CSV column
  const char* csv;   ///< compare.csv's column: `name`, except "effort" for effort_N2m2s
  double scale;      ///< the unit of `name` per SI unit (1e3: m -> mm)
  /// A cell of compare's table on stdout: `header` right-aligned in `width`, the value as
  /// printf "%*.*f" with `precision`, in the table's own unit (`scale`: 100 shows a share in %).
  struct Cell {
    const char* header;
    int width, precision;
    double scale;
  } table;
  bool robustness;  ///< summarised by a robustness study (optim/robustness.hpp), in table order
  /// Its panel in compare's tool-error statistics figure (`title` nullptr: no panel).
  struct Panel {
    const char* title;
    const char* ylabel;
  } panel;
  double (*metric)(const Metrics& m);  ///< the metric in SI units

  double value(const Metrics& m) const { return scale * metric(m); }
  double table_value(const Metrics& m) const { return table.scale * metric(m); }
};

/// tool_rms_mm, tool_mean_mm, tool_variance_mm2, tool_max_mm, tool_steady_rms_mm,
/// convergence_time_s, torque_variation_Nm_per_s, hf_power_share, effort_N2m2s, saturation_time_s,
/// sliding_rms (docs/METRICS.md defines each).
const std::vector<MetricColumn>& metric_columns();

}  // namespace smctune
