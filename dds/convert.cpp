#include "dds/convert.hpp"

#include <cmath>
#include <initializer_list>

#include "dds/topics.hpp"

namespace formation::dds {

namespace {
bool finite(std::initializer_list<double> values) {
  for (double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}
}  // namespace

msg::LeaderState to_msg(const LeaderState& l, long long step) {
  msg::LeaderState m;
  m.robot_id(kLeaderId);
  m.step(step);
  m.t_s(l.t_s);
  m.x_m(l.p.x());
  m.y_m(l.p.y());
  m.vx_mps(l.v.x());
  m.vy_mps(l.v.y());
  m.ax_mps2(l.a.x());
  m.ay_mps2(l.a.y());
  m.heading_rad(l.heading_rad);
  m.heading_rate_radps(l.heading_rate_radps);
  m.heading_accel_radps2(l.heading_accel_radps2);
  return m;
}

LeaderState from_msg(const msg::LeaderState& m) {
  LeaderState l;
  l.t_s = m.t_s();
  l.p = Vec2(m.x_m(), m.y_m());
  l.v = Vec2(m.vx_mps(), m.vy_mps());
  l.a = Vec2(m.ax_mps2(), m.ay_mps2());
  l.heading_rad = m.heading_rad();
  l.heading_rate_radps = m.heading_rate_radps();
  l.heading_accel_radps2 = m.heading_accel_radps2();
  return l;
}

bool is_valid(const msg::LeaderState& m) {
  return finite({m.t_s(), m.x_m(), m.y_m(), m.vx_mps(), m.vy_mps(), m.ax_mps2(), m.ay_mps2(),
                 m.heading_rad(), m.heading_rate_radps(), m.heading_accel_radps2()});
}

msg::PlantState to_msg(const PlantOutput& out, const PlantState& x, int robot, long long step,
                       double t_s) {
  msg::PlantState m;
  m.robot_id(static_cast<std::uint32_t>(robot));
  m.step(step);
  m.t_s(t_s);
  m.x_m(out.position.x());
  m.y_m(out.position.y());
  m.theta_rad(out.heading_rad);
  m.vx_mps(out.velocity.x());
  m.vy_mps(out.velocity.y());
  m.state().assign(x.data(), x.data() + x.size());
  return m;
}

PlantOutput output_of(const msg::PlantState& m) {
  PlantOutput o;
  o.position = Vec2(m.x_m(), m.y_m());
  o.velocity = Vec2(m.vx_mps(), m.vy_mps());
  o.heading_rad = m.theta_rad();
  return o;
}

bool state_of(const msg::PlantState& m, PlantState& x) {
  if (m.state().size() > static_cast<std::size_t>(kMaxPlantState)) return false;
  x.resize(static_cast<Eigen::Index>(m.state().size()));
  for (std::size_t i = 0; i < m.state().size(); ++i) x(static_cast<Eigen::Index>(i)) = m.state()[i];
  return true;
}

bool is_valid(const msg::PlantState& m, int expected_state_dim) {
  if (static_cast<int>(m.state().size()) != expected_state_dim) return false;
  for (double v : m.state()) {
    if (!std::isfinite(v)) return false;
  }
  return finite({m.t_s(), m.x_m(), m.y_m(), m.theta_rad(), m.vx_mps(), m.vy_mps()});
}

msg::AgentState to_msg(const AgentShared& s, int robot, long long step, double t_s) {
  msg::AgentState m;
  m.robot_id(static_cast<std::uint32_t>(robot));
  m.step(step);
  m.t_s(t_s);
  m.px_m(s.p.x());
  m.py_m(s.p.y());
  m.vx_mps(s.v.x());
  m.vy_mps(s.v.y());
  m.xd_m(s.desired.p.x());
  m.yd_m(s.desired.p.y());
  m.vxd_mps(s.desired.v.x());
  m.vyd_mps(s.desired.v.y());
  m.axd_mps2(s.desired.a.x());
  m.ayd_mps2(s.desired.a.y());
  return m;
}

AgentShared from_msg(const msg::AgentState& m) {
  AgentShared s;
  s.p = Vec2(m.px_m(), m.py_m());
  s.v = Vec2(m.vx_mps(), m.vy_mps());
  s.desired.p = Vec2(m.xd_m(), m.yd_m());
  s.desired.v = Vec2(m.vxd_mps(), m.vyd_mps());
  s.desired.a = Vec2(m.axd_mps2(), m.ayd_mps2());
  return s;
}

bool is_valid(const msg::AgentState& m) {
  return finite({m.t_s(), m.px_m(), m.py_m(), m.vx_mps(), m.vy_mps(), m.xd_m(), m.yd_m(),
                 m.vxd_mps(), m.vyd_mps(), m.axd_mps2(), m.ayd_mps2()});
}

bool is_valid(const msg::Command& m, int expected_input_dim) {
  if (static_cast<int>(m.input().size()) != expected_input_dim) return false;
  for (double v : m.input()) {
    if (!std::isfinite(v)) return false;
  }
  return finite({m.t_s(), m.ux(), m.uy(), m.x_m(), m.y_m(), m.theta_rad(), m.vx_mps(),
                 m.vy_mps(), m.xd_m(), m.yd_m()});
}

}  // namespace formation::dds
