// SMC with the exponential reaching law, the paper's eq. (34) with qdd_d where it prints dq_d:
// s = K3 e + de, v = qdd_d + K3 de + K1 s + K2 sign(s).
#include "model_based.hpp"
#include "rate_bounds.hpp"

namespace smctune {
namespace {

template <class Arm>
class SmcErl final : public law_detail::ModelBasedController<Arm> {
  using Base = law_detail::ModelBasedController<Arm>;
  using typename Base::Vec;
  using Base::finish;
  using Base::gain;
  using Base::joints;

 public:
  SmcErl(const typename Arm::Model& model, const Gains& g)
      : Base(model), k3_(gain(g, "K3")), k1_(gain(g, "K1")), k2_(gain(g, "K2")) {}
  void compute(const typename Base::Input& in, double, typename Base::Output& out) override {
    const Vec e = in.q_d - in.q, de = in.dq_d - in.dq;
    Vec v(joints());
    for (int i = 0; i < joints(); ++i) {
      const double s = k3_[i] * e[i] + de[i];
      out.s[i] = s;
      v[i] = in.qdd_d[i] + k3_[i] * de[i] + k1_[i] * s + k2_[i] * law_detail::sign(s);  // (34)
    }
    finish(in, v, out);
  }

 private:
  Vec k3_, k1_, k2_;
};

}  // namespace

const LawDescriptor& smc_erl_law() {
  static const LawDescriptor law{
      "smc-erl", "SMC-ERL", "#d55e00", "the paper's eq. (34) and gains K3 = 5, K1 = 20, K2 = 2",
      {law_detail::rate_gain("K3", 5, "sliding-surface slope [1/s]"),
       law_detail::rate_gain("K1", 20, "reaching-law linear gain [1/s]"),
       law_detail::switching_gain("K2", 2, "reaching-law switching gain [rad/s^2]")},
      nullptr,
      &law_detail::Makers<SmcErl>::ur, &law_detail::Makers<SmcErl>::chain};
  return law;
}

}  // namespace smctune
