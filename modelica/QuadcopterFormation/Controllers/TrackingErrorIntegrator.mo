within QuadcopterFormation.Controllers;
block TrackingErrorIntegrator "Integrated tracking error of the follower, paper eq. (21): der(e_y) = Y_F - Y_L - d"
  input Real x(unit="m") "Follower position along x (output Y_F)";
  input Real y(unit="m") "Follower position along y (output Y_F)";
  input Real z(unit="m") "Follower position along z (output Y_F)";
  input Real yl_x(unit="m") "Leader position along x (leader output Y_L, as received)";
  input Real yl_y(unit="m") "Leader position along y (leader output Y_L, as received)";
  input Real yl_z(unit="m") "Leader position along z (leader output Y_L, as received)";
  input Real d_x(unit="m") "Desired separation from the leader along x";
  input Real d_y(unit="m") "Desired separation from the leader along y";
  input Real d_z(unit="m") "Desired separation from the leader along z";
  output Real ey_x(unit="m.s", start=0, fixed=true) "Integrated tracking error along x";
  output Real ey_y(unit="m.s", start=0, fixed=true) "Integrated tracking error along y";
  output Real ey_z(unit="m.s", start=0, fixed=true) "Integrated tracking error along z";
equation
  der(ey_x) = x - yl_x - d_x;
  der(ey_y) = y - yl_y - d_y;
  der(ey_z) = z - yl_z - d_z;
  annotation(Documentation(info="<html>
<p>The integrator state of the follower's LQR-PI law: der(e_y) = Y_F - Y_L - d, starting
at zero. The rate depends on the inputs only, so over a communication step h with the
inputs held the embedded integrator gives forward Euler exactly,
e_y(t + h) = e_y(t) + h (Y_F - Y_L - d)(t). The outputs are the state: they do not
depend on the inputs at the same instant.</p>
</html>"));
end TrackingErrorIntegrator;
