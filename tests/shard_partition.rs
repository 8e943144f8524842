//! Shards partition the run ids: for any shard count and run count, the shards' id sets are
//! disjoint, cover 0..n, agree with `contains`, and have the announced sizes.

use aerotether::campaign::Shard;
use proptest::prelude::*;

proptest! {
    #[test]
    fn shards_are_disjoint_and_cover(count in 1u64..64, n in 0u64..5000) {
        let mut owner = vec![u64::MAX; n as usize];
        for k in 0..count {
            let shard = Shard::new(k, count).unwrap();
            let ids: Vec<u64> = shard.ids(n).collect();
            prop_assert_eq!(ids.len() as u64, shard.len(n));
            prop_assert!(ids.windows(2).all(|w| w[0] < w[1]));
            for id in ids {
                prop_assert!(id < n);
                prop_assert!(shard.contains(id));
                prop_assert_eq!(owner[id as usize], u64::MAX, "id {} in two shards", id);
                owner[id as usize] = k;
            }
        }
        prop_assert!(owner.iter().all(|&o| o != u64::MAX), "some id in no shard");
    }

    #[test]
    fn shard_syntax_round_trips(count in 1u64..1000, k in 0u64..1000) {
        let text = format!("{k}/{count}");
        match text.parse::<Shard>() {
            Ok(s) => {
                prop_assert!(k < count);
                prop_assert_eq!(s.to_string(), text);
            }
            Err(e) => {
                prop_assert!(k >= count);
                prop_assert_eq!(e.key, "--shard");
            }
        }
    }
}
