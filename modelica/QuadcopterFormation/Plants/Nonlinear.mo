within QuadcopterFormation.Plants;
model Nonlinear "Quadcopter nonlinear model (paper eq. 1) in its state form"
  extends QuadcopterFormation.Interfaces.PartialQuadcopter;
  parameter Real c_drag(unit="N.s/m", min=0) = 0 "Linear drag coefficient against the wind";
protected
  Real thrust_acc(unit="m/s2") "Total thrust divided by the mass, (u1 + m*g)/m";
equation
  thrust_acc = u1/m + g;
  der(x) = vx;
  der(vx) = -thrust_acc*sin(theta) + c_drag/m*(wind_x - vx);
  der(y) = vy;
  der(vy) = thrust_acc*cos(theta)*sin(phi) + c_drag/m*(wind_y - vy);
  der(z) = vz;
  der(vz) = thrust_acc*cos(theta)*cos(phi) - g + c_drag/m*(wind_z - vz);
  der(psi) = dpsi;
  der(dpsi) = u2;
  der(theta) = dtheta;
  der(dtheta) = u3;
  der(phi) = dphi;
  der(dphi) = u4;
  annotation(Documentation(info="<html>
<p>The paper's eq. (1) in its state form, with the control input u1 = u - m*g (the total
thrust u minus the hover thrust) and a linear drag against the wind:</p>
<pre>
  a = u1/m + g                      (thrust acceleration, u/m)
  der(x) = vx      der(vx) = -a*sin(theta)            + c_drag/m*(wind_x - vx)
  der(y) = vy      der(vy) =  a*cos(theta)*sin(phi)   + c_drag/m*(wind_y - vy)
  der(z) = vz      der(vz) =  a*cos(theta)*cos(phi) - g + c_drag/m*(wind_z - vz)
  der(psi) = dpsi      der(dpsi) = u2
  der(theta) = dtheta  der(dtheta) = u3
  der(phi) = dphi      der(dphi) = u4
</pre>
<p>With the default <code>c_drag = 0</code> the model is exactly the paper's. Linearised
about hover (all states and inputs zero) it gives <code>LinearHover</code>.</p>
</html>"),
    experiment(StartTime=0, StopTime=10, Tolerance=1e-8));
end Nonlinear;
