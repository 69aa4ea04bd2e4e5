//! Tables of a scenario that merge over their defaults: a table such as
//! `[devices.sensors.gyro_precise]` with one key keeps the datasheet value of every other key.
//!
//! Each function here is the `deserialize_with` of one field of [`crate::spec`]: it reads the
//! user's table, lays it over the serialised default (tables merge key by key, recursively; arrays
//! and values replace) and deserialises the result strictly, so unknown keys are still refused.
//! A table that gives every key yields exactly what it did before the merge existed.

use adcs_actuators::wheel::WheelParams;
use adcs_disturbances::Geometry;
use adcs_plant::{SensorSuite, SpaceWeather};
use serde::de::{DeserializeOwned, Deserializer, Error as _};
use serde::{Deserialize, Serialize};

/// Infante's centre-of-mass offset along x \[m\] (thesis §3), the default geometry's.
pub const INFANTE_COM_OFFSET_X_M: f64 = 0.007;

/// Lays `over` on `base`: tables merge key by key, anything else replaces.
pub fn merge_tables(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge_tables(b, o),
            (_, v) => {
                base.insert(key, v);
            }
        }
    }
}

/// The user's table for a `T`, merged over `default`.
fn over_default<'de, D, T>(deserializer: D, default: &T) -> Result<T, D::Error>
where
    D: Deserializer<'de>,
    T: Serialize + DeserializeOwned,
{
    let user = toml::Table::deserialize(deserializer)?;
    let mut merged = toml::Table::try_from(default)
        .map_err(|e| D::Error::custom(format!("serialising the default: {e}")))?;
    merge_tables(&mut merged, user);
    T::deserialize(toml::Value::Table(merged)).map_err(|e| D::Error::custom(e.message().trim()))
}

macro_rules! suite_device {
    ($name:ident, $ty:ty) => {
        #[doc = concat!("`[devices.sensors.", stringify!($name), "]` over the Infante datasheet values.")]
        pub fn $name<'de, D: Deserializer<'de>>(d: D) -> Result<Option<$ty>, D::Error> {
            match SensorSuite::infante().$name {
                Some(default) => over_default(d, &default).map(Some),
                None => <$ty>::deserialize(d).map(Some),
            }
        }
    };
}

suite_device!(gyro_coarse, adcs_sensors::gyro::GyroParams);
suite_device!(gyro_precise, adcs_sensors::gyro::GyroParams);
suite_device!(sun_sensor, adcs_sensors::sun_sensor::SunSensorParams);
suite_device!(mag_inner, adcs_sensors::magnetometer::MagnetometerParams);
suite_device!(mag_outer, adcs_sensors::magnetometer::MagnetometerParams);
suite_device!(star_tracker, adcs_sensors::star_tracker::StarTrackerParams);

/// A wheel's `params` over the table 7 wheel.
pub fn wheel_params<'de, D: Deserializer<'de>>(d: D) -> Result<Option<WheelParams>, D::Error> {
    over_default(d, &WheelParams::tekever_ec20()).map(Some)
}

/// `[spacecraft.geometry]` over Infante's (thesis §3).
pub fn geometry<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Geometry>, D::Error> {
    over_default(d, &Geometry::infante(INFANTE_COM_OFFSET_X_M)).map(Some)
}

/// `[environment.space_weather]` over the thesis' 150 / 150 / 4.
pub fn space_weather<'de, D: Deserializer<'de>>(d: D) -> Result<SpaceWeather, D::Error> {
    over_default(d, &SpaceWeather::default())
}

impl crate::Scenario {
    /// The scenario as the simulator reads it: every optional table that has a default (the
    /// sensor suite, each wheel's parameters, the geometry) filled in with it. The plant built
    /// from it is the plant built from `self`.
    pub fn resolved(&self) -> Self {
        let mut s = self.clone();
        let suite = SensorSuite::infante();
        let sensors = &mut s.devices.sensors;
        sensors.gyro_coarse = sensors.gyro_coarse.take().or(suite.gyro_coarse);
        sensors.gyro_precise = sensors.gyro_precise.take().or(suite.gyro_precise);
        sensors.sun_sensor = sensors.sun_sensor.take().or(suite.sun_sensor);
        sensors.mag_inner = sensors.mag_inner.take().or(suite.mag_inner);
        sensors.mag_outer = sensors.mag_outer.take().or(suite.mag_outer);
        sensors.star_tracker = sensors.star_tracker.take().or(suite.star_tracker);
        let added = s.timeline.iter_mut().filter_map(|e| match e {
            crate::TimelineEvent::AddWheel { wheel, .. } => Some(wheel),
            _ => None,
        });
        for wheel in s.devices.wheels.iter_mut().chain(added) {
            wheel.params.get_or_insert_with(WheelParams::tekever_ec20);
        }
        s.spacecraft
            .geometry
            .get_or_insert_with(|| Geometry::infante(INFANTE_COM_OFFSET_X_M));
        s
    }
}

#[cfg(test)]
mod tests {
    use crate::{ROLL30_SCENARIO, Scenario};
    use adcs_sensors::gyro::GyroParams;

    #[test]
    fn one_key_of_a_sensor_table_keeps_the_datasheet_values_of_the_others() {
        let text = format!(
            "{ROLL30_SCENARIO}\n[devices.sensors.gyro_precise]\narw_rad_per_sqrt_s = 1e-6\n"
        );
        let s = Scenario::parse("s.toml", &text).unwrap();
        let g = s.plant_setup().unwrap().sensors.gyro_precise.unwrap();
        let stim210 = GyroParams::stim210();
        assert_eq!(g.arw_rad_per_sqrt_s, 1e-6);
        assert_eq!(
            GyroParams {
                arw_rad_per_sqrt_s: stim210.arw_rad_per_sqrt_s,
                ..g
            },
            stim210
        );
    }

    #[test]
    fn a_misspelt_key_in_a_merged_table_is_refused_with_its_line() {
        let text = format!("{ROLL30_SCENARIO}\n[devices.sensors.gyro_precise]\narw = 1e-6\n");
        let e = Scenario::parse("s.toml", &text).unwrap_err().to_string();
        let table_line = text.lines().position(|l| l == "arw = 1e-6").unwrap();
        assert!(e.contains("unknown field `arw`"), "{e}");
        assert!(
            e.starts_with(&format!("s.toml: line {table_line}"))
                || e.starts_with(&format!("s.toml: line {}", table_line + 1)),
            "{e}"
        );
    }

    #[test]
    fn partial_wheel_geometry_and_space_weather_tables_merge() {
        let text = ROLL30_SCENARIO.replacen(
            "[[devices.wheels]]\n",
            "[[devices.wheels]]\nparams = { voltage_limit_v = 5.0 }\n",
            1,
        );
        let text = format!(
            "{text}\n[spacecraft.geometry.wings]\nsegments = 3\n[environment.space_weather]\nap = 15.0\n"
        );
        let s = Scenario::parse("s.toml", &text).unwrap_or_else(|e| panic!("{e}"));
        let setup = s.plant_setup().unwrap();
        let ec20 = adcs_actuators::wheel::WheelParams::tekever_ec20();
        assert_eq!(setup.wheels[0].params.voltage_limit_v, 5.0);
        assert_eq!(setup.wheels[0].params.resistance_ohm, ec20.resistance_ohm);
        assert_eq!(setup.wheels[1].params, ec20);
        let infante = adcs_disturbances::Geometry::infante(super::INFANTE_COM_OFFSET_X_M);
        assert_eq!(setup.geometry.wings.segments, 3);
        assert_eq!(setup.geometry.body, infante.body);
        assert_eq!(setup.space_weather.ap, 15.0);
        assert_eq!(setup.space_weather.f107_sfu, 150.0);
    }

    #[test]
    fn a_complete_table_reads_as_before() {
        // detumble_table8 gives every key of the coarse gyro: the merge changes nothing.
        let text = include_str!("../../../scenarios/detumble_table8.toml");
        let s = Scenario::parse("d.toml", text).unwrap();
        let table: toml::Table = toml::from_str(text).unwrap();
        let given: GyroParams = table["devices"]["sensors"]["gyro_coarse"]
            .clone()
            .try_into()
            .unwrap();
        assert_eq!(s.devices.sensors.gyro_coarse, Some(given));
    }
}
