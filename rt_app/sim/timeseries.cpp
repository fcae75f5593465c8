#include "rt_app/sim/timeseries.hpp"

#include "rt_app/output/output_set.hpp"

namespace svoc::sim {

TimeseriesWriter::TimeseriesWriter(const std::string& path) : f_(std::make_unique<out::AtomicFile>(path)) {
  f_->Write("t_s,v_pcc_a,v_pcc_b,v_pcc_c,i_inv_a,i_inv_b,i_inv_c,v_grid_a,v_grid_b,v_grid_c,"
             "p_a,p_b,p_c,q_a,q_b,q_c,irms_a,irms_b,irms_c,p_ref_a,p_ref_b,p_ref_c,freq_hz,"
             "v_ref_a,v_ref_b,v_ref_c,limiting,faulty,estimator,gates\n");
}

TimeseriesWriter::~TimeseriesWriter() = default;

void TimeseriesWriter::Close() { f_->Commit(); }

void TimeseriesWriter::Write(const TimeseriesRow& r) {
  f_->Printf("%.6f,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,"
               "%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,%.7g,%.5g,%.5g,%.5g,%d,%d,%d,%d\n",
               r.t_s, r.v_pcc_v[0], r.v_pcc_v[1], r.v_pcc_v[2], r.i_inv_a[0], r.i_inv_a[1], r.i_inv_a[2],
               r.v_grid_v[0], r.v_grid_v[1], r.v_grid_v[2], r.p_w[0], r.p_w[1], r.p_w[2], r.q_var[0],
               r.q_var[1], r.q_var[2], r.i_rms_a[0], r.i_rms_a[1], r.i_rms_a[2], r.p_ref_w[0],
               r.p_ref_w[1], r.p_ref_w[2], r.freq_hz, r.v_ref_v[0], r.v_ref_v[1], r.v_ref_v[2],
               r.limiting, r.faulty, r.estimator, r.gates ? 1 : 0);
}

}  // namespace svoc::sim
