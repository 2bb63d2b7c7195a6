within QuadcopterFormation.Controllers;
block LinkHold "Leader state received over a link: follows the sent state with a time constant T much shorter than the step"
  parameter Real T(unit="s", min=0) = 1e-4 "Time constant of the hold; much shorter than the communication step";
  parameter Real x0(unit="m") = 0 "Initial position along x of the sender (the value held before anything arrives)";
  parameter Real y0(unit="m") = 0 "Initial position along y of the sender";
  parameter Real z0(unit="m") = 0 "Initial position along z of the sender";
  input Real x(unit="m") "Position along x, sent";
  input Real vx(unit="m/s") "Velocity along x, sent";
  input Real y(unit="m") "Position along y, sent";
  input Real vy(unit="m/s") "Velocity along y, sent";
  input Real z(unit="m") "Position along z (up), sent";
  input Real vz(unit="m/s") "Velocity along z, sent";
  input Real psi(unit="rad") "Yaw angle, sent";
  input Real dpsi(unit="rad/s") "Yaw angle rate, sent";
  input Real theta(unit="rad") "Pitch angle, sent";
  input Real dtheta(unit="rad/s") "Pitch angle rate, sent";
  input Real phi(unit="rad") "Roll angle, sent";
  input Real dphi(unit="rad/s") "Roll angle rate, sent";
  output Real x_L(unit="m", start=x0, fixed=true) "Position along x, received";
  output Real vx_L(unit="m/s", start=0, fixed=true) "Velocity along x, received";
  output Real y_L(unit="m", start=y0, fixed=true) "Position along y, received";
  output Real vy_L(unit="m/s", start=0, fixed=true) "Velocity along y, received";
  output Real z_L(unit="m", start=z0, fixed=true) "Position along z (up), received";
  output Real vz_L(unit="m/s", start=0, fixed=true) "Velocity along z, received";
  output Real psi_L(unit="rad", start=0, fixed=true) "Yaw angle, received";
  output Real dpsi_L(unit="rad/s", start=0, fixed=true) "Yaw angle rate, received";
  output Real theta_L(unit="rad", start=0, fixed=true) "Pitch angle, received";
  output Real dtheta_L(unit="rad/s", start=0, fixed=true) "Pitch angle rate, received";
  output Real phi_L(unit="rad", start=0, fixed=true) "Roll angle, received";
  output Real dphi_L(unit="rad/s", start=0, fixed=true) "Roll angle rate, received";
equation
  T*der(x_L) = x - x_L;
  T*der(vx_L) = vx - vx_L;
  T*der(y_L) = y - y_L;
  T*der(vy_L) = vy - vy_L;
  T*der(z_L) = z - z_L;
  T*der(vz_L) = vz - vz_L;
  T*der(psi_L) = psi - psi_L;
  T*der(dpsi_L) = dpsi - dpsi_L;
  T*der(theta_L) = theta - theta_L;
  T*der(dtheta_L) = dtheta - dtheta_L;
  T*der(phi_L) = phi - phi_L;
  T*der(dphi_L) = dphi - dphi_L;
  annotation(Documentation(info="<html>
<p>A link that delivers the sender's state one communication step late, as the channel of
the formation does for its smallest delay. Each output is a state that follows its input
with the time constant T:</p>
<pre>
  T der(x_L) = x - x_L   (and so on for the 12 states)
</pre>
<p>Over a communication step h with the inputs held, x_L(t + h) = x(t) + (x_L(t) - x(t))
exp(-h/T): with T = h/100 the remainder exp(-100) = 4e-44 is far below rounding, so the
output at t_k is the input of t_{k-1} to within the integrator's tolerance (set the
parameter <code>tolerance</code>). The outputs are states: they do not depend on the
inputs at the same instant, so every Jacobi co-simulation master gives the same one-step
delay. Before the first step the outputs hold the sender's initial position (x0, y0, z0)
at rest, like the channel before its first sample arrives.</p>
</html>"));
end LinkHold;
