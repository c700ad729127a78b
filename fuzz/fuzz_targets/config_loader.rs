//! Any text given as a config must give a Config or a ConfigError, never a
//! panic; an accepted config must resolve to finite engine parameters.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(config) = granconv::io::config::Config::from_toml(text, "fuzz", &[])
    {
        let p = config.resolve().params;
        assert!(p.width.is_finite() && p.height.is_finite() && p.gravity.is_finite());
    }
});
