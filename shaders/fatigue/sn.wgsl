// CPU twin: src/fatigue/sn.rs — S–N curves and Miner damage of tooth cycles (issue: fatigue
// spectra, item 3). The damage of one cycle at stress s is `1/N = (s/s_lim)^k / N_knee`
// above the knee; below it the Miner rule decides. The power is taken in f32 (SPIR-V has no
// f64 pow): a relative error of about k·2⁻²⁴, far inside what `validate` allows. Shaft damage
// needs no power here: the host tabulates it per histogram cell (`cell_damage`).

/// `SnCurve`: slope k, cycles and stress (Pa) at the knee, the rule below it (MINER_ORIGINAL,
/// MINER_ELEMENTARY or MINER_HAIBACH).
struct SnCurve {
    k: f32,
    n_knee: f32,
    limit: f32,
    miner: u32,
}

/// Miner damage of one cycle at stress `s`, Pa (0 for `s ≤ 0`); `SnCurve::damage`.
fn sn_damage(c: SnCurve, s: f32) -> f32 {
    if (s <= 0.0) {
        return 0.0;
    }
    let ratio = s / c.limit;
    if (s >= c.limit || c.miner == MINER_ELEMENTARY) {
        return pow(ratio, c.k) / c.n_knee;
    }
    if (c.miner == MINER_HAIBACH) {
        return pow(ratio, 2.0 * c.k - 1.0) / c.n_knee;
    }
    return 0.0;
}

/// Tooth stresses from pair forces and the two tooth S–N curves; `ToothSn`.
struct ToothSn {
    // Bending stress per pair force `cF`, Pa/N; contact stress per √N `cH`, Pa/√N.
    c_f: f32,
    c_h: f32,
    pad0: u32,
    pad1: u32,
    bending: SnCurve,
    contact: SnCurve,
}

/// Damage of one pulsating bending cycle `0 → cF·F`; `ToothSn::bending_damage` (and, with
/// `F = F_sun + F_ring`, `reversed_bending_damage`).
fn bending_damage(sn: ToothSn, force: real) -> real {
    return real(sn_damage(sn.bending, sn.c_f * f32(force)));
}

/// Damage of one contact at `cH·√F`; `ToothSn::contact_damage`.
fn contact_damage(sn: ToothSn, force: real) -> real {
    return real(sn_damage(sn.contact, sn.c_h * sqrt(max(f32(force), 0.0))));
}
