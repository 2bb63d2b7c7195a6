within QuadcopterFormation;
package Plants "Quadcopter plant models behind the common interface"
  annotation(Documentation(info="<html>
<p>Each plant extends <code>Interfaces.PartialQuadcopter</code>. A new plant is one more
file here and one more line in <code>package.order</code>.</p>
</html>"));
end Plants;
