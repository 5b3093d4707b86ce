//! Growing the large per-step arrays without `Vec`'s doubling. The pair list and the matrices
//! hold 10⁸–10⁹ bytes at 10⁶ particles and their lengths drift by a few percent from step to
//! step; doubling on such a drift would leave up to half of each array allocated and unused.

/// Extra room, as a share of the length, kept when an array has to grow, so that the next
/// steps' drift fits without another reallocation.
pub const HEADROOM: usize = 8;

/// Sets `v` to `len` elements (new ones `fill`), reallocating to `len` plus an eighth when it
/// must grow, and giving memory back when it holds more than twice what is needed.
pub fn resize_with_headroom<T: Clone>(v: &mut Vec<T>, len: usize, fill: T) {
    resize_within(v, len, len + len / HEADROOM, fill);
}

/// Sets `v` to `len` elements (new ones `fill`), reallocating to `room` (at least `len`) when
/// it must grow, and giving memory back when it holds more than twice `room`.
pub fn resize_within<T: Clone>(v: &mut Vec<T>, len: usize, room: usize, fill: T) {
    let room = room.max(len);
    if v.capacity() < len {
        v.reserve_exact(room - v.len());
    } else if v.capacity() > 2 * room {
        v.truncate(len);
        v.shrink_to(room);
    }
    v.resize(len, fill);
}

/// Gives back the unused part of an array filled by pushes (which may have doubled it) when
/// it exceeds the headroom.
pub fn trim<T>(v: &mut Vec<T>) {
    let room = v.len() + v.len() / HEADROOM;
    if v.capacity() > room + room / HEADROOM {
        v.shrink_to(room);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn growth_keeps_an_eighth_of_headroom_and_large_drops_give_memory_back() {
        let mut v: Vec<u32> = Vec::new();
        resize_with_headroom(&mut v, 1000, 7);
        assert_eq!((v.len(), v.capacity()), (1000, 1125));
        assert!(v.iter().all(|&x| x == 7));
        // A drift within the headroom does not reallocate.
        resize_with_headroom(&mut v, 1100, 0);
        assert_eq!(v.capacity(), 1125);
        assert_eq!((v[999], v[1000]), (7, 0));
        // Past it, the new length plus an eighth, not double.
        resize_with_headroom(&mut v, 1200, 0);
        assert_eq!(v.capacity(), 1350);
        // Shrinking a little keeps the allocation; far below half of it gives memory back.
        resize_with_headroom(&mut v, 700, 0);
        assert_eq!(v.capacity(), 1350);
        resize_with_headroom(&mut v, 100, 0);
        assert_eq!((v.len(), v.capacity()), (100, 112));
    }

    #[test]
    fn trim_gives_back_what_pushes_doubled() {
        let mut v: Vec<u32> = Vec::new();
        for k in 0..1025 {
            v.push(k);
        }
        assert!(v.capacity() >= 2048);
        trim(&mut v);
        assert_eq!(v.capacity(), 1025 + 128);
        let before = v.capacity();
        trim(&mut v);
        assert_eq!(v.capacity(), before);
        assert_eq!(v, (0..1025).collect::<Vec<_>>());
    }
}
