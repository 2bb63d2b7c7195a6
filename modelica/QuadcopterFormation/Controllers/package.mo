within QuadcopterFormation;
package Controllers "Formation controllers of the paper as Modelica blocks"
  annotation(Documentation(info="<html>
<p>The leader's pole-placement state feedback and the follower's LQR-PI law, so that the
whole formation can be exported as FMUs and run in any FMI tool. Their gains are
parameters written from the design of <code>cosim_formation.control</code>.</p>
</html>"));
end Controllers;
