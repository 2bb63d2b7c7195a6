within QuadcopterFormation.Plants;
model LinearHover "Quadcopter linearised about hover (paper eq. 2)"
  extends QuadcopterFormation.Interfaces.PartialQuadcopter;
  parameter Real c_drag(unit="N.s/m", min=0) = 0 "Linear drag coefficient against the wind";
equation
  der(x) = vx;
  der(vx) = -g*theta + c_drag/m*(wind_x - vx);
  der(y) = vy;
  der(vy) = g*phi + c_drag/m*(wind_y - vy);
  der(z) = vz;
  der(vz) = u1/m + c_drag/m*(wind_z - vz);
  der(psi) = dpsi;
  der(dpsi) = u2;
  der(theta) = dtheta;
  der(dtheta) = u3;
  der(phi) = dphi;
  der(dphi) = u4;
  annotation(Documentation(info="<html>
<p>The paper's nonlinear model, eq. (1), linearised about hover (paper eq. 2):</p>
<pre>
  der(x) = vx      der(vx) = -g*theta + c_drag/m*(wind_x - vx)
  der(y) = vy      der(vy) =  g*phi   + c_drag/m*(wind_y - vy)
  der(z) = vz      der(vz) =  u1/m    + c_drag/m*(wind_z - vz)
  der(psi) = dpsi      der(dpsi) = u2
  der(theta) = dtheta  der(dtheta) = u3
  der(phi) = dphi      der(dphi) = u4
</pre>
<p>With the default <code>c_drag = 0</code> the wind has no effect and the model is
exactly the paper's eq. (2).</p>
</html>"),
    experiment(StartTime=0, StopTime=10, Tolerance=1e-8));
end LinearHover;
