// CPU twin: src/model/observe.rs — what a run reports at the end of a step (MODEL.md §9).
// The host widens it to f64 and forms the instantaneous phase current `isa` from (isd, isq)
// and t.

/// The outputs at one instant that are not already in `Eval`; `Observation`.
struct Observed {
    motor_speed: real,
    drum_speed: real,
    motor_torque: real,
    drum_load: real,
    sun_torque: real,
    carrier_torque: real,
    // Stator current: active and magnetising components and amplitude, A (peak); zero for
    // the Kloss motor.
    isd: real,
    isq: real,
    amp: real,
    slip: real,
}

/// Observes an evaluation; the circuit motor gives its currents at the instantaneous slip
/// (MODEL.md §9); `observe`.
fn observe(p: InstanceParams, e: Eval) -> Observed {
    var dq = vec2<real>(real(0), real(0));
    if (p.motor.kind == MOTOR_DQ) {
        dq = vec2<real>(e.isd, e.isq);
    } else if (p.motor.has_currents != 0u) {
        dq = stator_current_dq(p.motor, e.slip);
    }
    return Observed(
        e.omega_m,
        e.omega_d,
        e.motor_torque,
        e.drum_load,
        e.sun_torque,
        e.carrier_torque,
        dq.x,
        dq.y,
        sqrt(dq.x * dq.x + dq.y * dq.y),
        e.slip,
    );
}

/// One recorded row of a time series (`run --backend gpu`); mesh forces of planets 1…8.
struct ObservationRow {
    motor_speed: real,
    drum_speed: real,
    motor_torque: real,
    drum_load: real,
    sun_torque: real,
    carrier_torque: real,
    slip: real,
    isd: real,
    isq: real,
    pad: real,
    sp: array<real, MAX_PLANETS>,
    pr: array<real, MAX_PLANETS>,
}

/// The row of an observation and its mesh forces (unused planet slots hold zero forces).
fn observation_row(o: Observed, e: Eval) -> ObservationRow {
    let sp = array<real, 8>(
        e.sp[0].force, e.sp[1].force, e.sp[2].force, e.sp[3].force,
        e.sp[4].force, e.sp[5].force, e.sp[6].force, e.sp[7].force,
    );
    let pr = array<real, 8>(
        e.pr[0].force, e.pr[1].force, e.pr[2].force, e.pr[3].force,
        e.pr[4].force, e.pr[5].force, e.pr[6].force, e.pr[7].force,
    );
    return ObservationRow(
        o.motor_speed,
        o.drum_speed,
        o.motor_torque,
        o.drum_load,
        o.sun_torque,
        o.carrier_torque,
        o.slip,
        o.isd,
        o.isq,
        real(0),
        sp,
        pr,
    );
}
