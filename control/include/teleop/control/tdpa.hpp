// Time-domain passivity (TDPA: Ryu, Kwon & Hannaford 2004; Ryu, Artigas &
// Preusche 2010 for a delayed channel; Artigas et al. 2011 for
// position–position architectures) at one manipulator's port of the
// coupling (docs/control.md, "Stable through delay: TDPA").
//
// With a link, each manipulator's acceleration splits into the part that
// depends on its own state (applied by its node from its newest state:
// the own gains of FunctionCoordinator::own_gains) and the coupling c_i:
// what the other sites' states (and the references) make of it. The
// coupling's power on the arm, P_i = M_n c_i · v_i, is the port's: energy
// into the coupling network while P_i < 0 (the arm works against it),
// out of it while P_i > 0. The network of n ports is passive when
// Σ E_in ≥ Σ E_out; with the delay a port knows the others' input energy
// only as it was when sent, and keeps its own output below its share:
//   W_i(k) = Σ_{j≠i} E_in,j(k − d_ji) / (n − 1) − E_out,i(k) ≥ 0
// (for n = 2, the other port's whole input). W is the passivity observer.
// When the coupling's force would make it negative the passivity
// controller, a series damper on that force (the port takes velocity and
// gives force: impedance type), dissipates exactly the deficit:
//   F' = F − α v,  α = −W / (v² Ts).
// With `control` off (delay_compensation: none) the observer still runs,
// and −min W is what the delay study reports.
//
// Real-time contract: noexcept, no allocation.
#pragma once

namespace teleop::control {

class TdpaPort {
 public:
  TdpaPort(double period_s, bool control) noexcept : dt_(period_s), control_(control) {}

  // The coupling's force for this tick, the node's velocity estimate and
  // the others' input energy as last received (their share); returns the
  // force to apply, F' (F itself while W stays >= 0).
  double node_force(double force_N, double v_m_s, double remote_e_in_J) noexcept;

  double e_in() const noexcept { return e_in_; }              // input energy (J), to send
  double e_out() const noexcept { return e_out_; }            // output energy (J)
  double observed() const noexcept { return w_; }             // W (J)
  double damping() const noexcept { return damping_; }        // α this tick (N·s/m)
  double dissipated() const noexcept { return dissipated_; }  // Σ by the controller (J)

 private:
  double dt_;
  bool control_;
  double e_in_ = 0.0;
  double e_out_ = 0.0;
  double w_ = 0.0;
  double damping_ = 0.0;
  double dissipated_ = 0.0;
};

}  // namespace teleop::control
