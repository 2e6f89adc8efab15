// Computed-torque control, the paper's eq. (33): v = qdd_d + Kp e + Kd de + Ki int e.
#include "model_based.hpp"

namespace smctune {
namespace {

template <class Arm>
class Ctc final : public law_detail::ModelBasedController<Arm> {
  using Base = law_detail::ModelBasedController<Arm>;
  using typename Base::Vec;
  using Base::finish;
  using Base::gain;
  using Base::joints;

 public:
  Ctc(const typename Arm::Model& model, const Gains& g)
      : Base(model), kp_(gain(g, "Kp")), kd_(gain(g, "Kd")), ki_(gain(g, "Ki")) {}
  void reset() override {
    integral_.setZero();
    d_integral_.resize(joints(), 0);
  }
  void compute(const typename Base::Input& in, double dt, typename Base::Output& out) override {
    const Vec e = in.q_d - in.q, de = in.dq_d - in.dq;
    // eq. (33); the integral of e is the rectangle sum of the samples before this one
    const Vec v = in.qdd_d + kp_.cwiseProduct(e) + kd_.cwiseProduct(de) + ki_.cwiseProduct(integral_);
    integral_ += e * dt;
    out.s.setZero();
    finish(in, v, out);
  }
  void tangent(const typename Base::Input& in, double dt, const GainsTangent& dg, const TangentN& dQ, const TangentN& dV,
               Vec& v, TangentN& dv) override {
    const int p = static_cast<int>(dQ.cols());
    if (d_integral_.cols() != p) d_integral_.setZero(joints(), p);
    law_detail::joint_blocks(joints(), p, dv, [&](int i, int, auto jet, auto store) {
      const Jet e = jet(in.q_d[i] - in.q[i], dQ, -1), de = jet(in.dq_d[i] - in.dq[i], dV, -1);
      const Jet integral = jet(integral_[i], d_integral_);
      const Jet vi = in.qdd_d[i] + jet(kp_[i], dg[0]) * e + jet(kd_[i], dg[1]) * de + jet(ki_[i], dg[2]) * integral;
      v[i] = vi.a;
      store(vi, dv);
      store(integral + e * dt, d_integral_);
    });
  }

 private:
  using Jet = law_detail::Jet;
  Vec kp_, kd_, ki_;  // the descriptor's gains 0, 1, 2
  Vec integral_ = Base::zeros();
  TangentN d_integral_;  // the integral's tangent
};

}  // namespace

const LawDescriptor& ctc_law() {
  static const LawDescriptor law{
      "ctc", "CTC", "#0072b2",
      "the paper's eq. (33); Kd = 2 sqrt(Kp) (critical damping), Ki = 1",
      {gain_spec("Kp", 100, GainDomain::positive,
                "proportional gain [1/s^2]")
           .joint_wise()
           .log_bounds(0.01, 1e6,
                        "omega_n = 0.1 rad/s (1/T for the 10 s run): no effect within a run",
                        "omega_n = 1000 rad/s (1/dt): the sampled loop overshoots beyond omega_n dt = 1")
           .tuned_by_default()
           .scales_with_period(2),
       gain_spec("Kd", 20, GainDomain::positive,
                "derivative gain [1/s]")
           .joint_wise()
           .log_bounds(0.2, 2000,
                        "2 omega_n at omega_n = 1/T",
                        "2 omega_n at omega_n = 1/dt")
           .tuned_by_default()
           .scales_with_period(1),
       gain_spec("Ki", 1, GainDomain::non_negative,
                "integral gain [1/s^3]")
           .joint_wise()
           .log_bounds(1e-3, 1e6,
                        "1e-3 1/s^3: the integral adds under 1e-3 T^2 |e| = 1e-4 rad/s^2 per rad of error",
                        "above Routh-Hurwitz's Ki < Kp Kd for every Kp Kd < 1e6: unstable in most of the box")
           .tuned_by_default()},
      nullptr,
      &law_detail::Makers<Ctc>::ur, &law_detail::Makers<Ctc>::chain};
  return law;
}

}  // namespace smctune
