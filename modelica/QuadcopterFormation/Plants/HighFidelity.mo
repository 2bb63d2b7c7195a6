within QuadcopterFormation.Plants;
model HighFidelity "Quadcopter with rotor dynamics, motor lag, full rigid-body rotation and drag"
  extends QuadcopterFormation.Interfaces.PartialQuadcopter;
  parameter Real l(unit="m", min=0) = 0.23 "Distance from the centre of mass to each rotor axis";
  parameter Real Ixx(unit="kg.m2", min=0) = 7.5e-3 "Moment of inertia about the body x axis";
  parameter Real Iyy(unit="kg.m2", min=0) = 7.5e-3 "Moment of inertia about the body y axis";
  parameter Real Izz(unit="kg.m2", min=0) = 1.3e-2 "Moment of inertia about the body z axis";
  parameter Real Jr(unit="kg.m2", min=0) = 6e-5 "Moment of inertia of one rotor about its axis";
  parameter Real kf(unit="N.s2", min=0) = 3.13e-5 "Rotor thrust factor: thrust = kf*w^2";
  parameter Real km(unit="N.m.s2", min=0) = 7.5e-7 "Rotor drag factor: drag torque = km*w^2";
  parameter Real tau_m(unit="s", min=0) = 0.02 "Time constant of the first-order motor lag";
  parameter Real c_drag(unit="N.s/m", min=0) = 0.1 "Linear aerodynamic drag coefficient against the air";

  Real omega_x(unit="rad/s", start=0, fixed=true) "Body angular velocity about the body x axis (forward)";
  Real omega_y(unit="rad/s", start=0, fixed=true) "Body angular velocity about the body y axis (left)";
  Real omega_z(unit="rad/s", start=0, fixed=true) "Body angular velocity about the body z axis (up)";
  Real w1(unit="rad/s", start=sqrt(m*g/(4*kf)), fixed=true) "Speed of rotor 1 (front, clockwise seen from above)";
  Real w2(unit="rad/s", start=sqrt(m*g/(4*kf)), fixed=true) "Speed of rotor 2 (left, counter-clockwise)";
  Real w3(unit="rad/s", start=sqrt(m*g/(4*kf)), fixed=true) "Speed of rotor 3 (rear, clockwise)";
  Real w4(unit="rad/s", start=sqrt(m*g/(4*kf)), fixed=true) "Speed of rotor 4 (right, counter-clockwise)";
protected
  Real thrust_cmd(unit="N") "Total thrust commanded, u1 + m*g";
  Real tau_x_cmd(unit="N.m") "Torque about the body x axis commanded, -Ixx*u4";
  Real tau_y_cmd(unit="N.m") "Torque about the body y axis commanded, -Iyy*u3";
  Real tau_z_cmd(unit="N.m") "Torque about the body z axis commanded, Izz*u2";
  Real w1_sq_cmd(unit="rad2/s2") "Squared speed of rotor 1 solved from the commands";
  Real w2_sq_cmd(unit="rad2/s2") "Squared speed of rotor 2 solved from the commands";
  Real w3_sq_cmd(unit="rad2/s2") "Squared speed of rotor 3 solved from the commands";
  Real w4_sq_cmd(unit="rad2/s2") "Squared speed of rotor 4 solved from the commands";
  Real thrust(unit="N") "Total rotor thrust along the body z axis";
  Real tau_x(unit="N.m") "Rotor torque about the body x axis";
  Real tau_y(unit="N.m") "Rotor torque about the body y axis";
  Real tau_z(unit="N.m") "Rotor drag torque about the body z axis";
  Real w_gyro(unit="rad/s") "Net rotor speed about the body z axis, -w1 + w2 - w3 + w4";
equation
  // Allocation: [u1..u4] to thrust and torques, then to rotor speed commands.
  thrust_cmd = u1 + m*g;
  tau_x_cmd = -Ixx*u4;
  tau_y_cmd = -Iyy*u3;
  tau_z_cmd = Izz*u2;
  w1_sq_cmd = thrust_cmd/(4*kf) - tau_y_cmd/(2*kf*l) + tau_z_cmd/(4*km);
  w2_sq_cmd = thrust_cmd/(4*kf) + tau_x_cmd/(2*kf*l) - tau_z_cmd/(4*km);
  w3_sq_cmd = thrust_cmd/(4*kf) + tau_y_cmd/(2*kf*l) + tau_z_cmd/(4*km);
  w4_sq_cmd = thrust_cmd/(4*kf) - tau_x_cmd/(2*kf*l) - tau_z_cmd/(4*km);
  // Motors: first-order lag towards the commanded speed (a rotor does not reverse).
  der(w1) = (sqrt(max(w1_sq_cmd, 0)) - w1)/tau_m;
  der(w2) = (sqrt(max(w2_sq_cmd, 0)) - w2)/tau_m;
  der(w3) = (sqrt(max(w3_sq_cmd, 0)) - w3)/tau_m;
  der(w4) = (sqrt(max(w4_sq_cmd, 0)) - w4)/tau_m;
  // Rotor forces and torques in the body frame.
  thrust = kf*(w1^2 + w2^2 + w3^2 + w4^2);
  tau_x = kf*l*(w2^2 - w4^2);
  tau_y = kf*l*(w3^2 - w1^2);
  tau_z = km*(w1^2 - w2^2 + w3^2 - w4^2);
  w_gyro = -w1 + w2 - w3 + w4;
  // Translation in the earth frame (z up): thrust along the body z axis, gravity, drag.
  der(x) = vx;
  der(y) = vy;
  der(z) = vz;
  m*der(vx) = thrust*(-cos(psi)*sin(theta) - sin(psi)*cos(theta)*sin(phi)) + c_drag*(wind_x - vx);
  m*der(vy) = thrust*(-sin(psi)*sin(theta) + cos(psi)*cos(theta)*sin(phi)) + c_drag*(wind_y - vy);
  m*der(vz) = thrust*cos(theta)*cos(phi) - m*g + c_drag*(wind_z - vz);
  // Rotation: Euler's equations with the rotors' gyroscopic and reaction torques.
  Ixx*der(omega_x) = tau_x - (Izz - Iyy)*omega_y*omega_z - Jr*w_gyro*omega_y;
  Iyy*der(omega_y) = tau_y - (Ixx - Izz)*omega_z*omega_x + Jr*w_gyro*omega_x;
  Izz*der(omega_z) = tau_z - (Iyy - Ixx)*omega_x*omega_y
    - Jr*(-der(w1) + der(w2) - der(w3) + der(w4));
  // Euler-angle kinematics (the paper's angles, see the documentation).
  dpsi = (sin(theta)*omega_x + cos(theta)*omega_z)/cos(phi);
  dtheta = -omega_y - sin(phi)*dpsi;
  dphi = sin(theta)*omega_z - cos(theta)*omega_x;
  der(psi) = dpsi;
  der(theta) = dtheta;
  der(phi) = dphi;
  annotation(Documentation(info="<html>
<p>A quadcopter in the '+' configuration with rotor speeds as states, a first-order motor
lag, rotor thrust kf*w^2 and drag torque km*w^2, the allocation of the interface inputs to
rotor speed commands inside the model, the full rigid-body rotation with the inertia
matrix and the rotors' gyroscopic torque, Euler-angle kinematics and a linear
aerodynamic drag against the wind. It keeps the interface of
<code>Interfaces.PartialQuadcopter</code>: its hover linearisation on the twelve outputs is
the paper's eq. (2) with the motor lag as extra dynamics (and the drag), so the paper's
controllers fly it.</p>

<h4>Frames and angles</h4>
<p>Earth frame: x, y horizontal, z up. Body frame: x forward (towards rotor 1), y left
(rotor 2), z up along the rotor axes. The attitude is
R = Rz(psi)*Rx(-phi)*Ry(-theta) (body to earth), a Z-X-Y Euler sequence whose second and
third angles are the <em>negatives</em> of the paper's roll phi and pitch theta. With this
choice the thrust direction R*e3 at psi = 0 is (-sin(theta), cos(theta)*sin(phi),
cos(theta)*cos(phi)), exactly the paper's eq. (1); so a positive pitch theta accelerates
along -x and a positive roll phi along +y, as in eq. (2) (dvx = -g*theta, dvy = g*phi).
To first order theta and phi are the negatives of the aerospace Z-Y-X pitch and roll
about the body y and x axes, and psi is the yaw about z. The kinematics have their
singularity at phi = +-90 degrees.</p>

<h4>Equations</h4>
<pre>
  allocation (u1 in N; u2, u3, u4 the yaw, pitch, roll angular accelerations in rad/s2):
    T_c = u1 + m*g,  tx_c = -Ixx*u4,  ty_c = -Iyy*u3,  tz_c = Izz*u2
    w1_c^2 = T_c/(4 kf) - ty_c/(2 kf l) + tz_c/(4 km)     (front, clockwise)
    w2_c^2 = T_c/(4 kf) + tx_c/(2 kf l) - tz_c/(4 km)     (left, counter-clockwise)
    w3_c^2 = T_c/(4 kf) + ty_c/(2 kf l) + tz_c/(4 km)     (rear, clockwise)
    w4_c^2 = T_c/(4 kf) - tx_c/(2 kf l) - tz_c/(4 km)     (right, counter-clockwise)
  motors:  der(wi) = (sqrt(max(wi_c^2, 0)) - wi)/tau_m
  rotors:  T = kf*(w1^2 + w2^2 + w3^2 + w4^2)
           tx = kf*l*(w2^2 - w4^2),  ty = kf*l*(w3^2 - w1^2)
           tz = km*(w1^2 - w2^2 + w3^2 - w4^2),  wg = -w1 + w2 - w3 + w4
  translation:
    m*der(vx) = T*(-cos(psi)*sin(theta) - sin(psi)*cos(theta)*sin(phi)) + c_drag*(wind_x - vx)
    m*der(vy) = T*(-sin(psi)*sin(theta) + cos(psi)*cos(theta)*sin(phi)) + c_drag*(wind_y - vy)
    m*der(vz) = T*cos(theta)*cos(phi) - m*g + c_drag*(wind_z - vz)
  rotation (body rates wx, wy, wz):
    Ixx*der(wx) = tx - (Izz - Iyy)*wy*wz - Jr*wg*wy
    Iyy*der(wy) = ty - (Ixx - Izz)*wz*wx + Jr*wg*wx
    Izz*der(wz) = tz - (Iyy - Ixx)*wx*wy - Jr*der(wg)
  kinematics (outputs dpsi, dtheta, dphi):
    dpsi   = (sin(theta)*wx + cos(theta)*wz)/cos(phi)
    dtheta = -wy - sin(phi)*dpsi
    dphi   = sin(theta)*wz - cos(theta)*wx
    der(psi) = dpsi,  der(theta) = dtheta,  der(phi) = dphi
</pre>
<p>The rotation equations are those of the body and its four rotors together: the rotor
drag torques are external, the motor torques internal, and Jr*wg*e3 is the rotors'
angular momentum relative to the body. At hover the rotors turn at
w_h = sqrt(m*g/(4*kf)) (223.9 rad/s with the defaults), which is their start value, and
the vehicle holds its altitude with u = 0. Linearised about hover with the motor lag
left out (tau_m -> 0) the model is exactly eq. (2) plus the drag terms
-c_drag/m on the velocities. The drag is isotropic, so it is the same in the body and the
earth frame.</p>

<h4>Parameters and their source</h4>
<p>l, Ixx, Iyy, Izz, Jr, kf (the thrust factor b) and km (the drag factor d) are those of
the EPFL OS4 quadrotor: S. Bouabdallah, <em>Design and control of quadrotors with
application to autonomous flying</em>, PhD thesis no. 3727, EPFL, 2007, and
S. Bouabdallah and R. Siegwart, <em>Full control of a quadrotor</em>, IEEE/RSJ IROS 2007:
m = 0.65 kg, l = 0.23 m, Ixx = Iyy = 7.5e-3 kg.m2, Izz = 1.3e-2 kg.m2, Jr = 6e-5 kg.m2,
b = 3.13e-5 N.s2, d = 7.5e-7 N.m.s2. The mass keeps the interface's default 0.64 kg, the
paper's followers (1.5 % below the OS4's 0.65 kg), so that the paper's follower design
fits the plant; set <code>m = 0.65</code> for the OS4 itself. Assumed, not from that
source: the motor time constant tau_m = 0.02 s (a small brushless motor with its
propeller; the allocation and hover do not depend on it) and the drag coefficient
c_drag = 0.1 N.s/m (the order of the translational drag of a vehicle of this size).</p>
</html>"),
    experiment(StartTime=0, StopTime=10, Tolerance=1e-8));
end HighFidelity;
