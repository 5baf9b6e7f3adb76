use super::Time;

fn time(looping: bool) -> Time {
    Time { frame: 0.0, playing: true, speed: 1.0, looping, every_frame: false }
}

#[test]
fn time_loops_or_stops_at_the_end() {
    let mut t = time(true);
    t.advance(12.5, 10);
    assert_eq!(t.index(), 2);
    assert!(t.playing);
    let mut t = time(false);
    t.advance(12.5, 10);
    assert_eq!((t.index(), t.playing), (9, false));
}

#[test]
fn stepping_pauses_and_wraps_only_when_looping() {
    let mut t = time(true);
    t.step(-1, 10);
    assert_eq!((t.index(), t.playing), (9, false));
    let mut t = time(false);
    t.step(-1, 10);
    assert_eq!(t.index(), 0);
    t.seek(9);
    t.step(1, 10);
    assert_eq!(t.index(), 9);
}
