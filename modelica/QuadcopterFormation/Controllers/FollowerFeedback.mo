within QuadcopterFormation.Controllers;
block FollowerFeedback "Follower LQR-PI feedback of eq. (21) with e_y as an input: U = -K_I e_y - K_XF (X_F - E d) - K_XL X_L"
  parameter Real K_I[4, 3] = zeros(4, 3) "Gain on the integrated tracking error e_y; set from the design";
  parameter Real K_XF[4, 12] = zeros(4, 12) "Gain on the follower state X_F; set from the design";
  parameter Real K_XL[4, 12] = zeros(4, 12) "Gain on the leader state X_L; set from the design";
  input Real x(unit="m") "Position along x, follower state X_F";
  input Real vx(unit="m/s") "Velocity along x, follower state X_F";
  input Real y(unit="m") "Position along y, follower state X_F";
  input Real vy(unit="m/s") "Velocity along y, follower state X_F";
  input Real z(unit="m") "Position along z (up), follower state X_F";
  input Real vz(unit="m/s") "Velocity along z, follower state X_F";
  input Real psi(unit="rad") "Yaw angle, follower state X_F";
  input Real dpsi(unit="rad/s") "Yaw angle rate, follower state X_F";
  input Real theta(unit="rad") "Pitch angle, follower state X_F";
  input Real dtheta(unit="rad/s") "Pitch angle rate, follower state X_F";
  input Real phi(unit="rad") "Roll angle, follower state X_F";
  input Real dphi(unit="rad/s") "Roll angle rate, follower state X_F";
  input Real x_L(unit="m") "Position along x, leader state X_L as received";
  input Real vx_L(unit="m/s") "Velocity along x, leader state X_L as received";
  input Real y_L(unit="m") "Position along y, leader state X_L as received";
  input Real vy_L(unit="m/s") "Velocity along y, leader state X_L as received";
  input Real z_L(unit="m") "Position along z (up), leader state X_L as received";
  input Real vz_L(unit="m/s") "Velocity along z, leader state X_L as received";
  input Real psi_L(unit="rad") "Yaw angle, leader state X_L as received";
  input Real dpsi_L(unit="rad/s") "Yaw angle rate, leader state X_L as received";
  input Real theta_L(unit="rad") "Pitch angle, leader state X_L as received";
  input Real dtheta_L(unit="rad/s") "Pitch angle rate, leader state X_L as received";
  input Real phi_L(unit="rad") "Roll angle, leader state X_L as received";
  input Real dphi_L(unit="rad/s") "Roll angle rate, leader state X_L as received";
  input Real ey_x(unit="m.s") "Integrated tracking error along x";
  input Real ey_y(unit="m.s") "Integrated tracking error along y";
  input Real ey_z(unit="m.s") "Integrated tracking error along z";
  input Real d_x(unit="m") "Desired separation from the leader along x";
  input Real d_y(unit="m") "Desired separation from the leader along y";
  input Real d_z(unit="m") "Desired separation from the leader along z";
  output Real u1(unit="N") "Total thrust minus the hover thrust m*g";
  output Real u2(unit="rad/s2") "Yaw control input";
  output Real u3(unit="rad/s2") "Pitch control input";
  output Real u4(unit="rad/s2") "Roll control input";
protected
  Real xs[12] "Shifted follower state X_F - E d, in the state order";
  Real xl[12] "Leader state X_L, in the state order";
  Real ey[3] "Integrated tracking error e_y";
  Real U[4] "Control input, u1..u4";
equation
  ey[1] = ey_x;
  ey[2] = ey_y;
  ey[3] = ey_z;
  xs[1] = x - d_x;
  xs[2] = vx;
  xs[3] = y - d_y;
  xs[4] = vy;
  xs[5] = z - d_z;
  xs[6] = vz;
  xs[7] = psi;
  xs[8] = dpsi;
  xs[9] = theta;
  xs[10] = dtheta;
  xs[11] = phi;
  xs[12] = dphi;
  xl[1] = x_L;
  xl[2] = vx_L;
  xl[3] = y_L;
  xl[4] = vy_L;
  xl[5] = z_L;
  xl[6] = vz_L;
  xl[7] = psi_L;
  xl[8] = dpsi_L;
  xl[9] = theta_L;
  xl[10] = dtheta_L;
  xl[11] = phi_L;
  xl[12] = dphi_L;
  for i in 1:4 loop
    U[i] = -(K_I[i, 1]*ey[1] + K_I[i, 2]*ey[2] + K_I[i, 3]*ey[3]
      + K_XF[i, 1]*xs[1] + K_XF[i, 2]*xs[2] + K_XF[i, 3]*xs[3] + K_XF[i, 4]*xs[4]
      + K_XF[i, 5]*xs[5] + K_XF[i, 6]*xs[6] + K_XF[i, 7]*xs[7] + K_XF[i, 8]*xs[8]
      + K_XF[i, 9]*xs[9] + K_XF[i, 10]*xs[10] + K_XF[i, 11]*xs[11] + K_XF[i, 12]*xs[12]
      + K_XL[i, 1]*xl[1] + K_XL[i, 2]*xl[2] + K_XL[i, 3]*xl[3] + K_XL[i, 4]*xl[4]
      + K_XL[i, 5]*xl[5] + K_XL[i, 6]*xl[6] + K_XL[i, 7]*xl[7] + K_XL[i, 8]*xl[8]
      + K_XL[i, 9]*xl[9] + K_XL[i, 10]*xl[10] + K_XL[i, 11]*xl[11] + K_XL[i, 12]*xl[12]);
  end for;
  u1 = U[1];
  u2 = U[2];
  u3 = U[3];
  u4 = U[4];
  annotation(Documentation(info="<html>
<p>The feedback part of the follower's LQR-PI law, paper eq. (21), with the integrated
tracking error e_y = (ey_x, ey_y, ey_z) as an input (from
<code>TrackingErrorIntegrator</code>):</p>
<pre>
  U = -K_I e_y - K_XF (X_F - E d) - K_XL X_L
</pre>
<p>No state: the outputs follow the inputs directly. Splitting the integrator off lets a
co-simulation step the integrator with the plants (forward Euler over the communication
step) and evaluate this feedback at every communication point. Gains as in
<code>FollowerLQRPI</code>.</p>
</html>"));
end FollowerFeedback;
