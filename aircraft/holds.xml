<?xml version="1.0"?>
<!--
  rosefly's inner loops as a JSBSim system: turn-rate (bank), altitude and true-airspeed holds,
  run by JSBSim's own flight-control system in C++ (see rosefly/aircraft/holds.py, which loads
  it, sets its gains, trim and limits, and writes the three commands at the guidance rate).

  Properties are SI (m, m/s, rad, rad/s) unless their name says otherwise. The channel runs
  every `execrate` FDM frames (holds.py writes the attribute: the inner-loop rate, 10 Hz by default) and only
  while rosefly/holds/on is 1: JSBSim runs every channel on every frame while it trims, so the
  holds are kept off until trim is done.

  Integrator states are components that read their own output property (its value from the
  previous run) and clip it with <clipto>: a clipped state, as the loops need for anti-windup.
  holds.py restarts the loops by writing the states (integrals 0, the bank reference at the
  present bank) before switching them on, and writes the per-start constants (limits, trim,
  gains and the products with the channel's time step) so that each run computes little.
-->
<system name="rosefly holds">

  <property value="0">rosefly/holds/on</property>
  <property value="0.05">rosefly/holds/dt-sec</property>
  <!-- commands, written at the guidance rate -->
  <property value="0">rosefly/holds/turn-rate-cmd-rad_sec</property>
  <property value="0">rosefly/holds/altitude-cmd-m</property>
  <!-- the altitude command's reference: 0 (the command is above sea level), or the terrain ahead of a
       terrain-following aircraft (the command is then its height above that), written at the guidance rate -->
  <property value="0">rosefly/holds/terrain-ref-m</property>
  <property value="0">rosefly/holds/airspeed-cmd-mps</property>
  <!-- limits and the trimmed operating point, written once per start -->
  <property value="0.5773502691896257">rosefly/holds/tan-max-bank</property>
  <property value="5.662118262041637">rosefly/holds/max-lateral-accel</property>
  <property value="0.5061454830783556">rosefly/holds/protected-bank-rad</property>
  <property value="0.013089969389957471">rosefly/holds/bank-step-rad</property>
  <property value="0.1">rosefly/holds/bank-approach</property>
  <property value="0">rosefly/holds/trim/aileron</property>
  <property value="0">rosefly/holds/trim/elevator</property>
  <property value="0">rosefly/holds/trim/rudder</property>
  <property value="0">rosefly/holds/trim/throttle</property>
  <property value="0">rosefly/holds/trim/pitch-rad</property>
  <!-- gains (rosefly.aircraft.models.LoopGains, one property per field) -->
  <property value="0">rosefly/holds/gains/turn_rate_ki</property>
  <property value="0">rosefly/holds/gains/bank_kp</property>
  <property value="0">rosefly/holds/gains/bank_ki</property>
  <property value="0">rosefly/holds/gains/roll_rate_kd</property>
  <property value="1">rosefly/holds/gains/max_roll_rate</property>
  <property value="1">rosefly/holds/gains/bank_time_constant</property>
  <property value="0">rosefly/holds/gains/yaw_damper</property>
  <property value="0">rosefly/holds/gains/altitude_kp</property>
  <property value="0">rosefly/holds/gains/max_climb_rate</property>
  <property value="0">rosefly/holds/gains/climb_kp</property>
  <property value="0">rosefly/holds/gains/climb_ki</property>
  <property value="0">rosefly/holds/gains/max_pitch_offset</property>
  <property value="0">rosefly/holds/gains/pitch_kp</property>
  <property value="0">rosefly/holds/gains/pitch_rate_kd</property>
  <property value="0">rosefly/holds/gains/speed_kp</property>
  <property value="0">rosefly/holds/gains/speed_ki</property>
  <!-- the climb integral's bound max_pitch_offset / climb_ki (1e30 when climb_ki = 0) -->
  <property value="1e30">rosefly/holds/climb-integral-limit</property>
  <!-- the states, read by components ahead of the ones that write them -->
  <property value="0">rosefly/holds/turn-integral</property>
  <property value="0">rosefly/holds/bank-ref-rad</property>
  <property value="0">rosefly/holds/bank-integral</property>
  <property value="0">rosefly/holds/climb-integral</property>
  <property value="0">rosefly/holds/speed-integral</property>

  <channel name="rosefly holds" execute="rosefly/holds/on" execrate="6">

    <!-- Lateral. The turn-rate integral (heading lag behind the commanded turn) adds to the
         commanded rate; the coordinated-turn bank tan(phi) = V omega / g is the target. -->
    <fcs_function name="rosefly/holds/lateral-demand">
      <!-- V (omega + turn_rate_ki * integral), m/s^2, V at least 1 m/s -->
      <function>
        <product>
          <max><product><property>velocities/vtrue-fps</property><value>0.3048</value></product><value>1.0</value></max>
          <sum>
            <property>rosefly/holds/turn-rate-cmd-rad_sec</property>
            <product><property>rosefly/holds/gains/turn_rate_ki</property>
                     <property>rosefly/holds/turn-integral</property></product>
          </sum>
        </product>
      </function>
    </fcs_function>
    <fcs_function name="rosefly/holds/target-bank-rad">
      <function>
        <atan>
          <min>
            <max>
              <quotient><property>rosefly/holds/lateral-demand</property><value>9.80665</value></quotient>
              <property>-rosefly/holds/tan-max-bank</property>
            </max>
            <property>rosefly/holds/tan-max-bank</property>
          </min>
        </atan>
      </function>
    </fcs_function>
    <fcs_function name="rosefly/holds/turn-rate-error">
      <function><difference><property>rosefly/holds/turn-rate-cmd-rad_sec</property>
                            <property>velocities/psidot-rad_sec</property></difference></function>
    </fcs_function>
    <fcs_function name="rosefly/holds/turn-integral">
      <!-- integrate near the commanded rate only (|error| < 0.5 deg/s), and while the bank is at
           its limit only back from it; held within 10 deg of heading lag -->
      <function>
        <ifthen>
          <and>
            <lt><abs><property>rosefly/holds/turn-rate-error</property></abs><value>0.008726646259971648</value></lt>
            <or>
              <lt><abs><property>rosefly/holds/lateral-demand</property></abs>
                  <property>rosefly/holds/max-lateral-accel</property></lt>
              <nq><gt><property>rosefly/holds/turn-rate-error</property><value>0</value></gt>
                  <gt><property>rosefly/holds/lateral-demand</property><value>0</value></gt></nq>
            </or>
          </and>
          <sum><property>rosefly/holds/turn-integral</property>
               <product><property>rosefly/holds/turn-rate-error</property>
                        <property>rosefly/holds/dt-sec</property></product></sum>
          <property>rosefly/holds/turn-integral</property>
        </ifthen>
      </function>
      <clipto><min>-0.17453292519943295</min><max>0.17453292519943295</max></clipto>
    </fcs_function>
    <fcs_function name="rosefly/holds/bank-ref-rad">
      <!-- reference model: first order with time constant bank_time_constant (bank-approach =
           min(1, dt / tau)), rate-limited to max_roll_rate (bank-step-rad = max_roll_rate dt),
           easing into the target so that the bank does not overshoot its limit -->
      <function>
        <sum>
          <property>rosefly/holds/bank-ref-rad</property>
          <min>
            <max>
              <product>
                <difference><property>rosefly/holds/target-bank-rad</property>
                            <property>rosefly/holds/bank-ref-rad</property></difference>
                <property>rosefly/holds/bank-approach</property>
              </product>
              <property>-rosefly/holds/bank-step-rad</property>
            </max>
            <property>rosefly/holds/bank-step-rad</property>
          </min>
        </sum>
      </function>
    </fcs_function>
    <fcs_function name="rosefly/holds/bank-error-rad">
      <function><difference><property>rosefly/holds/bank-ref-rad</property>
                            <property>attitude/phi-rad</property></difference></function>
    </fcs_function>
    <fcs_function name="rosefly/holds/bank-integral">
      <!-- integrate within 3 deg of the reference only: no roll-in windup -->
      <function>
        <ifthen>
          <lt><abs><property>rosefly/holds/bank-error-rad</property></abs><value>0.05235987755982988</value></lt>
          <sum><property>rosefly/holds/bank-integral</property>
               <product><property>rosefly/holds/bank-error-rad</property>
                        <property>rosefly/holds/dt-sec</property></product></sum>
          <property>rosefly/holds/bank-integral</property>
        </ifthen>
      </function>
      <clipto><min>-0.2</min><max>0.2</max></clipto>
    </fcs_function>
    <fcs_function name="rosefly/holds/bank-predicted-rad">
      <!-- where the bank is heading: 0.3 s ahead at the present roll rate -->
      <function><sum><property>attitude/phi-rad</property>
                     <product><value>0.3</value><property>velocities/p-rad_sec</property></product></sum></function>
    </fcs_function>
    <fcs_function name="rosefly/holds/aileron-cmd">
      <!-- PI on bank error with roll-rate damping; past the protected bank (the limit less 1 deg)
           the ailerons push back hard, 4 bank_kp per rad of excess -->
      <function>
        <sum>
          <property>rosefly/holds/trim/aileron</property>
          <product><property>rosefly/holds/gains/bank_kp</property><property>rosefly/holds/bank-error-rad</property></product>
          <product><property>rosefly/holds/gains/bank_ki</property><property>rosefly/holds/bank-integral</property></product>
          <product><property>-rosefly/holds/gains/roll_rate_kd</property><property>velocities/p-rad_sec</property></product>
          <product>
            <value>-4</value><property>rosefly/holds/gains/bank_kp</property>
            <difference>
              <max><difference><property>rosefly/holds/bank-predicted-rad</property>
                               <property>rosefly/holds/protected-bank-rad</property></difference><value>0</value></max>
              <max><difference><property>-rosefly/holds/bank-predicted-rad</property>
                               <property>rosefly/holds/protected-bank-rad</property></difference><value>0</value></max>
            </difference>
          </product>
        </sum>
      </function>
      <clipto><min>-1</min><max>1</max></clipto>
      <output>fcs/aileron-cmd-norm</output>
    </fcs_function>

    <!-- the steady level turn at the present bank, w cos(theta) with w = g tan(phi) / V: body
         rates beyond it are damped -->
    <fcs_function name="rosefly/holds/steady-turn-rad_sec">
      <function>
        <quotient>
          <product><value>9.80665</value><tan><property>attitude/phi-rad</property></tan>
                   <cos><property>attitude/theta-rad</property></cos></product>
          <max><product><property>velocities/vtrue-fps</property><value>0.3048</value></product><value>1.0</value></max>
        </quotient>
      </function>
    </fcs_function>
    <fcs_function name="rosefly/holds/rudder-cmd">
      <!-- yaw damper: + rudder yaws left, so excess right yaw rate needs + rudder -->
      <function>
        <sum>
          <property>rosefly/holds/trim/rudder</property>
          <product>
            <property>rosefly/holds/gains/yaw_damper</property>
            <difference>
              <property>velocities/r-rad_sec</property>
              <product><property>rosefly/holds/steady-turn-rad_sec</property>
                       <cos><property>attitude/phi-rad</property></cos></product>
            </difference>
          </product>
        </sum>
      </function>
      <clipto><min>-1</min><max>1</max></clipto>
      <output>fcs/rudder-cmd-norm</output>
    </fcs_function>

    <!-- Longitudinal: altitude (the command above its reference: sea level, or the terrain ahead) -> climb
         rate -> pitch attitude -> elevator (+ pitches nose down) -->
    <fcs_function name="rosefly/holds/climb-cmd-mps">
      <function>
        <product>
          <property>rosefly/holds/gains/altitude_kp</property>
          <difference><sum><property>rosefly/holds/altitude-cmd-m</property>
                           <property>rosefly/holds/terrain-ref-m</property></sum>
                      <product><property>position/h-sl-ft</property><value>0.3048</value></product></difference>
        </product>
      </function>
      <clipto><min>-rosefly/holds/gains/max_climb_rate</min><max>rosefly/holds/gains/max_climb_rate</max></clipto>
    </fcs_function>
    <fcs_function name="rosefly/holds/climb-error-mps">
      <function>
        <sum><property>rosefly/holds/climb-cmd-mps</property>
             <product><property>velocities/v-down-fps</property><value>0.3048</value></product></sum>
      </function>
    </fcs_function>
    <fcs_function name="rosefly/holds/climb-integral">
      <!-- anti-windup: the integral alone never asks for more than the pitch limit -->
      <function>
        <sum><property>rosefly/holds/climb-integral</property>
             <product><property>rosefly/holds/climb-error-mps</property>
                      <property>rosefly/holds/dt-sec</property></product></sum>
      </function>
      <clipto><min>-rosefly/holds/climb-integral-limit</min><max>rosefly/holds/climb-integral-limit</max></clipto>
    </fcs_function>
    <fcs_function name="rosefly/holds/pitch-offset-rad">
      <function>
        <sum>
          <product><property>rosefly/holds/gains/climb_kp</property><property>rosefly/holds/climb-error-mps</property></product>
          <product><property>rosefly/holds/gains/climb_ki</property><property>rosefly/holds/climb-integral</property></product>
        </sum>
      </function>
      <clipto><min>-rosefly/holds/gains/max_pitch_offset</min><max>rosefly/holds/gains/max_pitch_offset</max></clipto>
    </fcs_function>
    <fcs_function name="rosefly/holds/elevator-cmd">
      <function>
        <sum>
          <property>rosefly/holds/trim/elevator</property>
          <product>
            <property>-rosefly/holds/gains/pitch_kp</property>
            <difference>
              <sum><property>rosefly/holds/trim/pitch-rad</property><property>rosefly/holds/pitch-offset-rad</property></sum>
              <property>attitude/theta-rad</property>
            </difference>
          </product>
          <product>
            <property>rosefly/holds/gains/pitch_rate_kd</property>
            <difference>
              <property>velocities/q-rad_sec</property>
              <product><property>rosefly/holds/steady-turn-rad_sec</property>
                       <sin><property>attitude/phi-rad</property></sin></product>
            </difference>
          </product>
        </sum>
      </function>
      <clipto><min>-1</min><max>1</max></clipto>
      <output>fcs/elevator-cmd-norm</output>
    </fcs_function>

    <!-- Speed: PI on throttle, integrating only while the throttle is inside 0..1 or the error
         would bring it back (conditional integration) -->
    <fcs_function name="rosefly/holds/airspeed-error-mps">
      <function><difference><property>rosefly/holds/airspeed-cmd-mps</property><product><property>velocities/vtrue-fps</property><value>0.3048</value></product></difference></function>
    </fcs_function>
    <fcs_function name="rosefly/holds/throttle-demand">
      <function>
        <sum>
          <property>rosefly/holds/trim/throttle</property>
          <product><property>rosefly/holds/gains/speed_kp</property><property>rosefly/holds/airspeed-error-mps</property></product>
          <product><property>rosefly/holds/gains/speed_ki</property><property>rosefly/holds/speed-integral</property></product>
        </sum>
      </function>
    </fcs_function>
    <fcs_function name="rosefly/holds/speed-integral">
      <function>
        <ifthen>
          <or>
            <and><gt><property>rosefly/holds/throttle-demand</property><value>0</value></gt>
                 <lt><property>rosefly/holds/throttle-demand</property><value>1</value></lt></and>
            <nq><ge><property>rosefly/holds/throttle-demand</property><value>1</value></ge>
                <gt><property>rosefly/holds/airspeed-error-mps</property><value>0</value></gt></nq>
          </or>
          <sum><property>rosefly/holds/speed-integral</property>
               <product><property>rosefly/holds/airspeed-error-mps</property>
                        <property>rosefly/holds/dt-sec</property></product></sum>
          <property>rosefly/holds/speed-integral</property>
        </ifthen>
      </function>
    </fcs_function>
    <pure_gain name="rosefly/holds/throttle-cmd">
      <!-- holds.py adds an output per further engine of the model -->
      <input>rosefly/holds/throttle-demand</input>
      <gain>1</gain>
      <clipto><min>0</min><max>1</max></clipto>
      <output>fcs/throttle-cmd-norm[0]</output>
    </pure_gain>

  </channel>
</system>
