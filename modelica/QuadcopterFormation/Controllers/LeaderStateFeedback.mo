within QuadcopterFormation.Controllers;
block LeaderStateFeedback "Leader pole placement: U = -K_L (X - E r)"
  parameter Real K[4, 12] = zeros(4, 12)
    "State-feedback gain K_L (rows u1..u4, columns in the state order); set from the design";
  input Real r_x(unit="m") "Commanded position along x";
  input Real r_y(unit="m") "Commanded position along y";
  input Real r_z(unit="m") "Commanded position along z";
  input Real x(unit="m") "Position along x, leader state";
  input Real vx(unit="m/s") "Velocity along x, leader state";
  input Real y(unit="m") "Position along y, leader state";
  input Real vy(unit="m/s") "Velocity along y, leader state";
  input Real z(unit="m") "Position along z (up), leader state";
  input Real vz(unit="m/s") "Velocity along z, leader state";
  input Real psi(unit="rad") "Yaw angle, leader state";
  input Real dpsi(unit="rad/s") "Yaw angle rate, leader state";
  input Real theta(unit="rad") "Pitch angle, leader state";
  input Real dtheta(unit="rad/s") "Pitch angle rate, leader state";
  input Real phi(unit="rad") "Roll angle, leader state";
  input Real dphi(unit="rad/s") "Roll angle rate, leader state";
  output Real u1(unit="N") "Total thrust minus the hover thrust m*g";
  output Real u2(unit="rad/s2") "Yaw control input";
  output Real u3(unit="rad/s2") "Pitch control input";
  output Real u4(unit="rad/s2") "Roll control input";
protected
  Real e[12] "State error X - E r, in the state order";
  Real U[4] "Control input, u1..u4";
equation
  e[1] = x - r_x;
  e[2] = vx;
  e[3] = y - r_y;
  e[4] = vy;
  e[5] = z - r_z;
  e[6] = vz;
  e[7] = psi;
  e[8] = dpsi;
  e[9] = theta;
  e[10] = dtheta;
  e[11] = phi;
  e[12] = dphi;
  for i in 1:4 loop
    U[i] = -(K[i, 1]*e[1] + K[i, 2]*e[2] + K[i, 3]*e[3] + K[i, 4]*e[4]
      + K[i, 5]*e[5] + K[i, 6]*e[6] + K[i, 7]*e[7] + K[i, 8]*e[8]
      + K[i, 9]*e[9] + K[i, 10]*e[10] + K[i, 11]*e[11] + K[i, 12]*e[12]);
  end for;
  u1 = U[1];
  u2 = U[2];
  u3 = U[3];
  u4 = U[4];
  annotation(Documentation(info="<html>
<p>The leader's state feedback of the paper, U = -K_L (X - E r): X is the leader's state in
the plant interface's order (x, vx, y, vy, z, vz, psi, dpsi, theta, dtheta, phi, dphi),
r = (r_x, r_y, r_z) the commanded position, and E puts r into the position entries of the
state (x, y, z). No state of its own: the outputs follow the inputs directly.</p>
<p>The gain <code>K</code> defaults to zero; the design step
(<code>cosim_formation.control.design_leader</code>) computes it and writes it into the
FMU's parameters (<code>K[i,j]</code>).</p>
</html>"));
end LeaderStateFeedback;
