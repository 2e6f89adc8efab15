#pragma once
// Internal to optim: the bookkeeping of one search stage, shared by the drivers of the NLopt, Ceres,
// pagmo2 and built-in algorithms (search.cpp, pagmo_stages.cpp).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>
#include <string>

#include "smctune/search.hpp"

namespace smctune::detail {

using Clock = std::chrono::steady_clock;

/// Why a stage ended before its optimiser finished on its own.
enum class Halt { none, stop_requested, budget, time, error };

/// The bookkeeping of one stage: budget, clock, stop flag, best point, monitor calls and the
/// objective's exceptions (held here while a C library unwinds, rethrown by run_stage).
class StageRun {
 public:
  StageRun(const Objective& objective, const StageOptions& options, SearchMonitor& monitor)
      : objective_(objective), options_(options), monitor_(monitor), t0_(Clock::now()),
        u_(objective.dim), r_(std::max(objective.residual_count, 0)) {}

  /// Polls the stop flag, the evaluation budget and the wall clock. False: the stage must end now.
  bool may_continue() {
    if (halt_ != Halt::none) return false;
    if (monitor_.stop && monitor_.stop->load()) halt_ = Halt::stop_requested;
    else if (count_ >= options_.max_evaluations) halt_ = Halt::budget;
    else if (options_.max_seconds > 0 && elapsed() >= options_.max_seconds) halt_ = Halt::time;
    return halt_ == Halt::none;
  }

  /// cost at x (clamped to the box). False if the stage must end (nothing was evaluated then).
  bool cost_at(const double* x, double& cost) {
    if (!load(x)) return false;
    if (take_start(cost)) return true;
    if (!may_continue()) return false;
    return guarded([&] { record(cost = objective_.cost(u_)); });
  }

  /// residuals at x (clamped to the box) into r[0..residual_count), for Ceres. Once the stage must
  /// end, nothing is evaluated and the start's residuals are returned instead: a failing cost
  /// function makes Ceres log an ERROR line to stderr, while a constant is harmless (the best point
  /// is kept here, not taken from Ceres) and the iteration callback ends the solve.
  bool residuals_at(const double* x, double* r) {
    const int m = objective_.residual_count;
    const auto give = [&](const Eigen::VectorXd& v) {
      std::copy(v.data(), v.data() + m, r);
      return true;
    };
    if (!load(x) || !may_continue()) return start_r_.size() == m ? give(start_r_) : false;
    double unused = 0;
    if (take_start(unused)) return give(start_r_);
    try {
      objective_.residuals(u_, r_);
      if (r_.size() != m)
        throw std::logic_error("objective.residuals returned " + std::to_string(r_.size()) +
                               " residuals, expected " + std::to_string(m));
      record(r_.squaredNorm());
    } catch (...) {
      error_ = std::current_exception();
      halt_ = Halt::error;
      return start_r_.size() == m ? give(start_r_) : false;
    }
    return give(r_);
  }

  /// The residuals and their exact Jacobian (residual_count x dim) at x (clamped to the box), for
  /// Ceres; one evaluation. Once the stage must end, the start's residuals and a zero Jacobian.
  bool residual_jacobian_at(const double* x, double* r, double* J_row_major) {
    const int m = objective_.residual_count, n = objective_.dim;
    const auto give_start = [&] {
      if (start_r_.size() != m) return false;
      std::copy(start_r_.data(), start_r_.data() + m, r);
      std::fill(J_row_major, J_row_major + static_cast<std::ptrdiff_t>(m) * n, 0.0);
      return true;
    };
    if (!load(x) || !may_continue()) return give_start();
    try {
      objective_.residual_jacobian(u_, r_, J_);
      if (r_.size() != m || J_.rows() != m || J_.cols() != n)
        throw std::logic_error("objective.residual_jacobian returned the wrong sizes");
      record(r_.squaredNorm());
    } catch (...) {
      error_ = std::current_exception();
      halt_ = Halt::error;
      return give_start();
    }
    std::copy(r_.data(), r_.data() + m, r);
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(J_row_major, m, n) = J_;
    return true;
  }

  /// The cost's parts and their gradients at x (clamped to the box), for the gradient stages; one
  /// evaluation, recorded with the aggregated cost. False if the stage must end.
  bool parts_at(const double* x, Eigen::VectorXd& c, Eigen::MatrixXd& G) {
    if (!load(x) || !may_continue()) return false;
    return guarded([&] {
      const double cost = objective_.parts(u_, c, G);
      if (c.size() != objective_.parts_count || G.rows() != objective_.parts_count || G.cols() != objective_.dim)
        throw std::logic_error("objective.parts returned the wrong sizes");
      record(cost);
    });
  }

  /// Evaluates the start (through residuals for Ceres, so its first call can reuse them).
  void evaluate_start(const Eigen::VectorXd& start, bool least_squares) {
    start_u_ = start;
    bool ok = false;
    if (least_squares) {
      Eigen::VectorXd r(objective_.residual_count);
      ok = residuals_at(start.data(), r.data());
      rethrow_error();
      if (ok) start_r_ = r;
      cost_of_start_ = r.squaredNorm();
    } else {
      ok = cost_at(start.data(), cost_of_start_);
      rethrow_error();
    }
    start_unused_ = ok && count_ > 0;
  }

  void rethrow_error() const {
    if (error_) std::rethrow_exception(error_);
  }

  double elapsed() const { return std::chrono::duration<double>(Clock::now() - t0_).count(); }
  Halt halt() const { return halt_; }
  long count() const { return count_; }
  bool has_best() const { return count_ > 0; }
  const Eigen::VectorXd& best_u() const { return best_u_; }
  double best_cost() const { return best_cost_; }

 private:
  /// The optimiser's first request for the start costs nothing (it was evaluated just before): once
  /// only, so that the stage's count and NLopt's own count stay equal.
  bool take_start(double& cost) {
    if (!start_unused_ || u_ != start_u_) return false;
    start_unused_ = false;
    cost = cost_of_start_;
    return true;
  }

  /// Runs f; an exception is kept (rethrow_error) and ends the stage: false then.
  template <class F>
  bool guarded(F&& f) {
    try {
      f();
    } catch (...) {
      error_ = std::current_exception();
      halt_ = Halt::error;
      return false;
    }
    return true;
  }

  bool load(const double* x) {
    for (int i = 0; i < objective_.dim; ++i) {
      if (!std::isfinite(x[i])) {  // would be a defect of the optimiser; refuse it loudly
        error_ = std::make_exception_ptr(
            std::logic_error("run_stage: the optimiser proposed a non-finite point"));
        halt_ = Halt::error;
        return false;
      }
      u_[i] = std::clamp(x[i], 0.0, 1.0);
    }
    return true;
  }

  void record(double cost) {
    if (!std::isfinite(cost))
      throw std::runtime_error("objective returned a non-finite cost at evaluation " +
                               std::to_string(monitor_.evaluations_before + count_ + 1));
    ++count_;
    if (count_ == 1 || cost < best_cost_) {
      best_cost_ = cost;
      best_u_ = u_;
    }
    if (monitor_.on_evaluation) {
      eval_.index = monitor_.evaluations_before + count_;
      eval_.stage = monitor_.stage;
      eval_.seconds = monitor_.seconds_before + elapsed();
      eval_.cost = cost;
      eval_.best_cost = best_cost_;
      eval_.u = u_;
      monitor_.on_evaluation(eval_);
    }
  }

  const Objective& objective_;
  const StageOptions& options_;
  SearchMonitor& monitor_;
  Clock::time_point t0_;
  Eigen::VectorXd u_, r_;
  Eigen::MatrixXd J_;
  long count_ = 0;
  Halt halt_ = Halt::none;
  std::exception_ptr error_;
  Eigen::VectorXd best_u_;
  double best_cost_ = std::numeric_limits<double>::infinity();
  bool start_unused_ = false;
  Eigen::VectorXd start_u_, start_r_;
  double cost_of_start_ = 0;
  Evaluation eval_;
};

inline const char* halt_words(Halt h) {
  switch (h) {
    case Halt::stop_requested: return "forced stop";
    case Halt::budget: return "maxeval reached";
    case Halt::time: return "maxtime reached";
    case Halt::error: return "objective failed";
    case Halt::none: break;
  }
  return "";
}

/// The pagmo2 stages (pg_cmaes, pg_sade, pg_pso), in pagmo_stages.cpp (pagmo's headers are heavy).
std::string run_pagmo(StageRun& run, const Objective& objective, const StageOptions& options,
                      const Eigen::VectorXd& start);

}  // namespace smctune::detail
