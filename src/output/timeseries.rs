//! The columns of `timeseries.parquet` (issue contract): f64, units in the names.

use crate::model::observe::Observation;

/// A time series being recorded, column by column.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeSeries {
    planets: usize,
    has_currents: bool,
    /// Column names in file order.
    names: Vec<String>,
    /// One vector per column, same order as `names`.
    data: Vec<Vec<f64>>,
}

impl TimeSeries {
    /// Columns `t_s, motor_speed_rad_s, drum_speed_rad_s, motor_torque_nm, drum_load_nm,
    /// sun_torque_nm, carrier_torque_nm, mesh_force_sp_1_n … mesh_force_sp_N_n,
    /// mesh_force_pr_1_n … mesh_force_pr_N_n`, then, for motors with currents,
    /// `stator_current_a_a, stator_current_d_a, stator_current_q_a, stator_current_amp_a`,
    /// and `slip`.
    pub fn new(planets: usize, has_currents: bool) -> Self {
        let mut names: Vec<String> = [
            "t_s",
            "motor_speed_rad_s",
            "drum_speed_rad_s",
            "motor_torque_nm",
            "drum_load_nm",
            "sun_torque_nm",
            "carrier_torque_nm",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        names.extend((1..=planets).map(|n| format!("mesh_force_sp_{n}_n")));
        names.extend((1..=planets).map(|n| format!("mesh_force_pr_{n}_n")));
        if has_currents {
            for c in [
                "stator_current_a_a",
                "stator_current_d_a",
                "stator_current_q_a",
                "stator_current_amp_a",
            ] {
                names.push(c.to_string());
            }
        }
        names.push("slip".to_string());
        let data = vec![Vec::new(); names.len()];
        TimeSeries {
            planets,
            has_currents,
            names,
            data,
        }
    }

    /// Appends one row.
    pub fn push(&mut self, o: &Observation) {
        let mut row = vec![
            o.t,
            o.motor_speed,
            o.drum_speed,
            o.motor_torque,
            o.drum_load,
            o.sun_torque,
            o.carrier_torque,
        ];
        row.extend_from_slice(&o.sp[..self.planets]);
        row.extend_from_slice(&o.pr[..self.planets]);
        if self.has_currents {
            let c = o.currents.expect("a motor with currents observes them");
            let a = c.a.expect("a row is observed with its phase current");
            row.extend_from_slice(&[a, c.d, c.q, c.amp]);
        }
        row.push(o.slip);
        for (col, v) in self.data.iter_mut().zip(row) {
            col.push(v);
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.data[0].len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The column called `name`, if any.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.data[i].as_slice())
    }

    /// Column names and data in file order.
    pub fn columns(&self) -> impl Iterator<Item = (&str, &[f64])> {
        self.names
            .iter()
            .map(|s| s.as_str())
            .zip(self.data.iter().map(|v| v.as_slice()))
    }
}
