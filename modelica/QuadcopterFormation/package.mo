within;
package QuadcopterFormation "Quadcopter plant models for leader-follower formation flight"
  annotation(Documentation(info="<html>
<p>Plant models of a quadcopter for the co-simulation of formation flight. Every plant
extends <code>Interfaces.PartialQuadcopter</code> and so offers the same inputs, outputs
and parameters, in SI units, which makes the plants swappable.</p>
</html>"));
end QuadcopterFormation;
