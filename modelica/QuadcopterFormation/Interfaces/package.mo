within QuadcopterFormation;
package Interfaces "Partial models that fix the plant interface"
  annotation(Documentation(info="<html>
<p>The interface every quadcopter plant offers; see <code>PartialQuadcopter</code>.</p>
</html>"));
end Interfaces;
