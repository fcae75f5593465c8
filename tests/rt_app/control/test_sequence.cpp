// Quadrature-signal generator and symmetrical components, eqs. (19)-(22).
#include <gtest/gtest.h>

#include <array>

#include "rt_app/control/qsg.hpp"
#include "rt_app/control/sequence.hpp"
#include "tests/support/test_common.hpp"

namespace svoc::test {
namespace {

using control::Qsg;
using control::Sequences;

// A known unbalanced set: analytic phasors (A peak) of phase a of each sequence.
const Complex kPos = std::polar(8.0, 10.0 * kPi / 180);
const Complex kNeg = std::polar(2.5, -30.0 * kPi / 180);
const Complex kZero = std::polar(1.2, 45.0 * kPi / 180);

struct Recovery {
  Sequences seq;       // recovered at the end
  double worst_rel;    // worst relative phasor error over the checked window
};

// Feeds the set (plus dc offsets) through three QSGs and checks the recovered sequences from
// `check_from_s` on against the analytic ones rotated to the sample time.
Recovery Recover(const std::array<double, 3>& dc, double check_from_s, double until_s) {
  const auto p = ShippedParams();
  std::array<Qsg, 3> q;
  for (auto& g : q) g = Qsg(p.qsg.k, p.qsg.k_dc, kTs, kW50, 2 * kPi * p.qsg.retune_hz);
  const control::AbcZ truth = control::FromSequences({kPos, kNeg, kZero});
  Recovery r{{}, 0.0};
  for (int k = 0; k * kTs <= until_s; ++k) {
    const double t = k * kTs;
    control::AbcZ z;
    for (int x = 0; x < 3; ++x) z[x] = q[x].Step(Inst(truth[x], kW50, t) + dc[x], kW50);
    r.seq = control::SymmetricalComponents(z);
    if (t >= check_from_s) {
      const Complex rot = std::polar(1.0, kW50 * t);
      r.worst_rel = std::max({r.worst_rel, std::abs(r.seq.pos - kPos * rot) / std::abs(kPos),
                              std::abs(r.seq.neg - kNeg * rot) / std::abs(kNeg),
                              std::abs(r.seq.zero - kZero * rot) / std::abs(kZero)});
    }
  }
  return r;
}

TEST(SymmetricalComponents, ExactOnIdealAnalyticSignals) {
  const auto z = control::FromSequences({kPos, kNeg, kZero});
  const auto s = control::SymmetricalComponents(z);
  EXPECT_NEAR(std::abs(s.pos - kPos), 0.0, 1e-12);
  EXPECT_NEAR(std::abs(s.neg - kNeg), 0.0, 1e-12);
  EXPECT_NEAR(std::abs(s.zero - kZero), 0.0, 1e-12);
  // Phase order: a positive-sequence phase b lags a by 120 deg, a negative-sequence one leads it.
  const auto zp = control::FromSequences({kPos, {}, {}});
  EXPECT_NEAR(WrapDeg(std::arg(zp[1] / zp[0]) * 180 / kPi), -120.0, 1e-9);
  const auto zn = control::FromSequences({{}, kNeg, {}});
  EXPECT_NEAR(WrapDeg(std::arg(zn[1] / zn[0]) * 180 / kPi), 120.0, 1e-9);
}

TEST(SymmetricalComponents, KnownUnbalancedSetRecoveredWithinOnePercentWithinThreeCycles) {
  const Recovery r = Recover({0.0, 0.0, 0.0}, 0.060, 0.5);
  EXPECT_LT(r.worst_rel, 0.01);
}

TEST(SymmetricalComponents, OneAmpDcOffsetDoesNotLeakIntoTheComponents) {
  // 1 A dc on phase a's measured current; after settling the components are unchanged to < 1 % of
  // the fundamental (8 A positive sequence).
  const Recovery with_dc = Recover({1.0, 0.0, 0.0}, 0.3, 0.5);
  const Recovery clean = Recover({0.0, 0.0, 0.0}, 0.3, 0.5);
  const double fundamental = std::abs(kPos);
  EXPECT_LT(std::abs(with_dc.seq.pos - clean.seq.pos) / fundamental, 0.01);
  EXPECT_LT(std::abs(with_dc.seq.neg - clean.seq.neg) / fundamental, 0.01);
  EXPECT_LT(std::abs(with_dc.seq.zero - clean.seq.zero) / fundamental, 0.01);
}

TEST(Qsg, PlainSogiWouldLeakDcIntoTheQuadratureButOursDoesNot) {
  // Pure dc input: our QSG's outputs go to zero and its dc state to the offset.
  const auto p = ShippedParams();
  Qsg q(p.qsg.k, p.qsg.k_dc, kTs, kW50, 1.0);
  for (int k = 0; k < 10000; ++k) q.Step(1.0, kW50);
  EXPECT_LT(std::abs(q.output()), 1e-3);
  EXPECT_NEAR(q.dc(), 1.0, 1e-3);
}

TEST(Qsg, QuadratureLagsBy90DegreesWithUnitGainAfterRetuning) {
  const auto p = ShippedParams();
  const double w = 2 * kPi * 50.4;  // off-nominal: the QSG retunes to the caller's frequency
  Qsg q(p.qsg.k, p.qsg.k_dc, kTs, kW50, 2 * kPi * p.qsg.retune_hz);
  Complex z;
  double t = 0;
  for (int k = 0; k < 10000; ++k) {
    t = k * kTs;
    z = q.Step(10.0 * std::cos(w * t), w);
  }
  EXPECT_NEAR(q.tuned_omega(), w, 1e-9);
  // analytic: 10 e^{j w t}
  EXPECT_NEAR(std::abs(z - std::polar(10.0, w * t)), 0.0, 0.01 * 10.0);
}

}  // namespace
}  // namespace svoc::test
