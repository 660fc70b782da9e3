//! Weather presets, after CARLA's ClearNoon, CloudyNoon, WetNoon, WetCloudyNoon,
//! HardRainNoon and ClearSunset, plus fog. A preset is only a set of shading
//! parameters: sky, sun, road wetness and fog; the geometry never changes.

use std::fmt;
use std::str::FromStr;

/// A named weather preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Weather {
    #[default]
    Clear,
    Cloudy,
    Wet,
    WetCloudy,
    Rain,
    Sunset,
    Fog,
}

/// Error for an unknown weather name; lists the valid ones.
#[derive(Debug, Clone, thiserror::Error)]
#[error("unknown weather `{name}`; valid: {}", Weather::NAMES.join(", "))]
pub struct UnknownWeather {
    pub name: String,
}

impl Weather {
    pub const ALL: [Weather; 7] = [Weather::Clear, Weather::Cloudy, Weather::Wet, Weather::WetCloudy, Weather::Rain, Weather::Sunset, Weather::Fog];
    pub const NAMES: [&'static str; 7] = ["clear", "cloudy", "wet", "wet-cloudy", "rain", "sunset", "fog"];

    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// The shading parameters of this preset.
    pub fn params(self) -> WeatherParams {
        let clear = WeatherParams {
            sky_zenith: [0.20, 0.42, 0.80],
            sky_horizon: [0.62, 0.76, 0.92],
            sun_dir: sun_direction(135.0, 55.0),
            sun_color: [1.00, 0.97, 0.90],
            ambient: [0.42, 0.46, 0.52],
            fog_color: [0.70, 0.78, 0.88],
            fog_density: 0.002,
            wetness: 0.0,
            clouds: 0.15,
        };
        match self {
            Weather::Clear => clear,
            Weather::Cloudy => WeatherParams {
                sky_zenith: [0.55, 0.58, 0.62],
                sky_horizon: [0.74, 0.76, 0.78],
                sun_color: [0.45, 0.45, 0.46],
                ambient: [0.58, 0.59, 0.61],
                fog_color: [0.72, 0.74, 0.76],
                fog_density: 0.004,
                clouds: 0.85,
                ..clear
            },
            Weather::Wet => WeatherParams { wetness: 0.8, ..clear },
            Weather::WetCloudy => WeatherParams { wetness: 0.8, ..Weather::Cloudy.params() },
            Weather::Rain => WeatherParams {
                sky_zenith: [0.33, 0.35, 0.38],
                sky_horizon: [0.50, 0.52, 0.55],
                sun_color: [0.25, 0.25, 0.26],
                ambient: [0.42, 0.43, 0.45],
                fog_color: [0.48, 0.50, 0.53],
                fog_density: 0.012,
                wetness: 1.0,
                clouds: 1.0,
                ..clear
            },
            Weather::Sunset => WeatherParams {
                sky_zenith: [0.22, 0.28, 0.52],
                sky_horizon: [0.98, 0.58, 0.30],
                sun_dir: sun_direction(250.0, 8.0),
                sun_color: [1.00, 0.62, 0.34],
                ambient: [0.30, 0.27, 0.33],
                fog_color: [0.85, 0.58, 0.42],
                fog_density: 0.003,
                clouds: 0.3,
                ..clear
            },
            Weather::Fog => WeatherParams {
                sky_zenith: [0.70, 0.72, 0.74],
                sky_horizon: [0.78, 0.79, 0.80],
                sun_color: [0.35, 0.35, 0.35],
                ambient: [0.60, 0.61, 0.62],
                fog_color: [0.76, 0.77, 0.78],
                fog_density: 0.045,
                clouds: 1.0,
                ..clear
            },
        }
    }
}

/// Unit vector towards the sun from an azimuth (degrees CCW from east) and an
/// elevation above the horizon (degrees).
fn sun_direction(azimuth_deg: f32, elevation_deg: f32) -> [f32; 3] {
    let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
    [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()]
}

impl fmt::Display for Weather {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Weather {
    type Err = UnknownWeather;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let key = s.trim().to_ascii_lowercase().replace('_', "-");
        Self::ALL.into_iter().find(|w| w.name() == key).ok_or_else(|| UnknownWeather { name: s.to_string() })
    }
}

/// Shading parameters of a preset (linear RGB).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeatherParams {
    pub sky_zenith: [f32; 3],
    pub sky_horizon: [f32; 3],
    /// Unit vector towards the sun.
    pub sun_dir: [f32; 3],
    pub sun_color: [f32; 3],
    /// Sky light, applied to all surfaces.
    pub ambient: [f32; 3],
    pub fog_color: [f32; 3],
    /// Exponential fog density per metre.
    pub fog_density: f32,
    /// 0 dry .. 1 soaked: darker asphalt that mirrors the sky.
    pub wetness: f32,
    /// 0 blue sky .. 1 overcast.
    pub clouds: f32,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_bad_name_lists_valid_ones() {
        for w in Weather::ALL {
            assert_eq!(w.name().parse::<Weather>().ok(), Some(w));
        }
        assert_eq!("Wet_Cloudy".parse::<Weather>().ok(), Some(Weather::WetCloudy));
        let err = "snow".parse::<Weather>().unwrap_err().to_string();
        assert!(err.contains("snow") && err.contains("clear") && err.contains("sunset"), "{err}");
    }

    #[test]
    fn presets_differ() {
        for (i, a) in Weather::ALL.iter().enumerate() {
            for b in &Weather::ALL[i + 1..] {
                assert_ne!(a.params(), b.params(), "{a} vs {b}");
            }
        }
    }
}
