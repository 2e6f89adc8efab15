#pragma once
// PNG figures of a `compare` run, drawn by gnuplot from the trace CSV files.
#include <string>
#include <vector>

namespace smctune::cli {

/// A gnuplot single-quoted string literal: no escapes inside except '' for a quote. A control
/// character (a newline would end the literal and start a command) becomes '?': every string from
/// a file reaches a script only through here, as data.
std::string gq(const std::string& s);

/// Draws, for each experiment, the figures of the paper's Figures 3-14 from
/// <dir>/traces/<experiment>_<controller>.csv and <dir>/compare.csv into <dir>/figures/:
/// <experiment>_{path,tool_error,joints,errors,torques,stats}.png, and summary.png (tool RMS error
/// of every run). The gnuplot scripts stay there (<experiment>.gp, summary.gp; re-run them from that
/// directory), gnuplot's messages go to gnuplot.log. Returns a one-line note for the user (where
/// the figures are, or why there are none: gnuplot missing or failing is reported, not fatal).
/// `joints[e]`: experiment e's arm's joints (a panel each). `torque_variation[e][c]`: law c's total
/// torque variation in experiment e (the most chattering torques are drawn first, under the others).
std::string make_compare_figures(const std::string& dir, const std::vector<std::string>& experiments,
                                 const std::vector<int>& joints, const std::vector<std::vector<double>>& torque_variation);

}  // namespace smctune::cli
