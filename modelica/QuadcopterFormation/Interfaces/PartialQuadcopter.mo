within QuadcopterFormation.Interfaces;
partial model PartialQuadcopter "Plant interface of a quadcopter: inputs, outputs, parameters"
  parameter Real m(unit="kg", min=0) = 0.64 "Mass";
  parameter Real g(unit="m/s2") = 9.81 "Gravitational acceleration";
  parameter Real x0(unit="m") = 0 "Initial position along the earth-fixed x axis";
  parameter Real y0(unit="m") = 0 "Initial position along the earth-fixed y axis";
  parameter Real z0(unit="m") = 0 "Initial position along the earth-fixed z axis (up)";

  input Real u1(unit="N") "Total thrust minus the hover thrust m*g";
  input Real u2(unit="rad/s2") "Yaw control input (yaw angular acceleration)";
  input Real u3(unit="rad/s2") "Pitch control input (pitch angular acceleration)";
  input Real u4(unit="rad/s2") "Roll control input (roll angular acceleration)";
  input Real wind_x(unit="m/s") "Wind velocity along the earth-fixed x axis";
  input Real wind_y(unit="m/s") "Wind velocity along the earth-fixed y axis";
  input Real wind_z(unit="m/s") "Wind velocity along the earth-fixed z axis";

  output Real x(unit="m", start=x0, fixed=true) "Position along x";
  output Real vx(unit="m/s", start=0, fixed=true) "Velocity along x";
  output Real y(unit="m", start=y0, fixed=true) "Position along y";
  output Real vy(unit="m/s", start=0, fixed=true) "Velocity along y";
  output Real z(unit="m", start=z0, fixed=true) "Position along z (up)";
  output Real vz(unit="m/s", start=0, fixed=true) "Velocity along z";
  output Real psi(unit="rad", start=0, fixed=true) "Yaw angle";
  output Real dpsi(unit="rad/s", start=0, fixed=true) "Yaw angle rate";
  output Real theta(unit="rad", start=0, fixed=true) "Pitch angle";
  output Real dtheta(unit="rad/s", start=0, fixed=true) "Pitch angle rate";
  output Real phi(unit="rad", start=0, fixed=true) "Roll angle";
  output Real dphi(unit="rad/s", start=0, fixed=true) "Roll angle rate";
  annotation(Documentation(info="<html>
<p>The interface that makes plants swappable. Inputs: <code>u1</code> is the total thrust
minus the hover thrust m*g (N); <code>u2</code>, <code>u3</code>, <code>u4</code> are the
yaw, pitch and roll control inputs (in the paper's model, angular accelerations, rad/s2);
<code>wind_x</code>, <code>wind_y</code>, <code>wind_z</code> the wind velocity (m/s).
Outputs: the paper's twelve states in its order,
x, vx, y, vy, z, vz, psi, dpsi, theta, dtheta, phi, dphi.
Parameters: mass <code>m</code>, gravity <code>g</code> and the initial position
(<code>x0</code>, <code>y0</code>, <code>z0</code>); the vehicle starts at rest and level.</p>
<p>A model that extends this class adds the equations of its dynamics.</p>
</html>"));
end PartialQuadcopter;
