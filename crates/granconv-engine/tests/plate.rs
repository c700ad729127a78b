//! The vibrating plate's contact times against a brute-force search
//! ([`granconv_engine::plate::audit`]): 10⁵ random cases per waveform, with
//! disks far above, in the plate's band, resting on it, rising slowly while
//! the plate catches them from below, just lifted off, and grazing it.

use granconv_engine::plate::Waveform;
use granconv_engine::plate::audit::audit;

fn check(waveform: Waveform, seed: u64) {
    let a = audit(waveform, 100_000, seed);
    eprintln!(
        "{waveform}: {} hits agree (worst {:.1e}), {} grazes between scan points confirmed, {} misses agree",
        a.hits, a.worst, a.grazes, a.misses
    );
    assert!(a.failures.is_empty(), "{} failures, the first: {}", a.failures.len(), a.failures[0]);
    assert!(a.worst <= 1e-10, "worst {}", a.worst);
    // the cases must exercise every branch
    assert!(a.hits > 50_000 && a.misses > 1000 && a.grazes > 0, "{a:?}");
}

#[test]
fn sine_plate_contact_times_agree_with_a_brute_force_search() {
    check(Waveform::Sine, 1);
}

#[test]
fn sawtooth_plate_contact_times_agree_with_a_brute_force_search() {
    check(Waveform::Sawtooth, 2);
}
