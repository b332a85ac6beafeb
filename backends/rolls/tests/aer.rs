//! AER words: hand-derived encodings, rejection of everything outside the map, exact round trips.

use proptest::prelude::*;
use snn_rolls::{AerWord, AerWordError, BiasCode, Dpi, LtpLatch, StpLatch, addr, decode_words};

fn enc(w: AerWord) -> u32 {
    match w.encode() {
        Ok(x) => x,
        Err(e) => panic!("{w:?}: {e}"),
    }
}

#[test]
fn address_words_match_hand_derived_values() {
    assert_eq!(
        enc(AerWord::Stimulus {
            row: 515,
            neuron: 7
        }),
        515 * 256 + 7
    );
    let w0 = AerWord::StpLatch {
        latch: StpLatch::W0,
        value: true,
        pre: 3,
        post: 9,
    };
    assert_eq!(enc(w0), 133_632 + (2 * 2 + 1) * 65_536 + 3 * 256 + 9);
    let conn = AerWord::LtpLatch {
        latch: LtpLatch::Connect,
        value: true,
        pre: 255,
        post: 0,
    };
    assert_eq!(enc(conn), 788_992 + 65_536 + 255 * 256);
    let state = AerWord::LtpState {
        high: true,
        pre: 1,
        post: 2,
    };
    assert_eq!(enc(state), 1_051_136 + 65_536 + 256 + 2);
    assert_eq!(enc(AerWord::SetTau1 { neuron: 255 }), 1_249_281);
    assert_eq!(enc(AerWord::ResetTau2Deassert), 1_249_283);
    assert_eq!(
        enc(AerWord::MonitorDpi {
            dpi: Dpi::Vdpii,
            neuron: 1
        }),
        1_247_744 + 4 * 256 + 1
    );
    assert_eq!(enc(AerWord::MonitorMembrane { neuron: 4 }), 1_249_288);
    assert_eq!(enc(AerWord::Mux { select: 3 }), 1_249_545);
}

#[test]
fn bias_words_match_hand_derived_values() {
    // IF_TAU1_N default: 15p (coarse 7, reversed 7), fine 40, LowBias, Normal, N, enabled.
    let tau1 = AerWord::Bias {
        id: 9,
        code: BiasCode {
            coarse: 7,
            fine: 40,
            high: false,
            ntype: true,
            cascode: false,
            enable: true,
        },
    };
    let bits = (9 << 16) | (7 << 12) | (40 << 4) | 0b0111;
    assert_eq!(tau1.bias_bits23(), Ok(bits));
    assert_eq!(bits, 619_143);
    assert_eq!(enc(tau1), (1 << 31) | ((bits & 0xffff) << 7) | 9);
    assert_eq!(enc(tau1), 2_151_236_489);
    // IF_DC_P: 3.2u (coarse 1, reversed 4), fine 7, HighBias, Normal, P, enabled.
    let dc = AerWord::Bias {
        id: 7,
        code: BiasCode {
            coarse: 1,
            fine: 7,
            high: true,
            ntype: false,
            cascode: false,
            enable: true,
        },
    };
    assert_eq!(
        dc.bias_bits23(),
        Ok((7 << 16) | (4 << 12) | (7 << 4) | 0b1101)
    );
    // SSN (66): 6-bit form with the 63<<10 marker.
    let ssn = AerWord::Bias {
        id: 66,
        code: BiasCode {
            coarse: 0,
            fine: 40,
            high: true,
            ntype: true,
            cascode: true,
            enable: true,
        },
    };
    assert_eq!(
        ssn.bias_bits23(),
        Ok((66 << 16) | (63 << 10) | (40 << 4) | 0b1011)
    );
    assert_eq!(AerWord::decode(enc(ssn)), Ok(ssn));
    assert_eq!(tau1.bias_current(), Some(15e-12 * 40.0 / 256.0));
}

#[test]
fn words_outside_the_map_are_rejected_with_their_index() {
    for bad in [
        133_120,
        133_631,
        1_249_540,
        1_249_541,
        addr::MUX_END,
        (1 << 22) - 1,
    ] {
        assert_eq!(
            AerWord::decode(bad),
            Err(AerWordError::Unmapped(bad)),
            "{bad}"
        );
    }
    assert_eq!(
        AerWord::decode((1 << 31) | 67),
        Err(AerWordError::UnknownBias(67))
    );
    assert_eq!(
        AerWord::decode((1 << 31) | (1 << 23)),
        Err(AerWordError::BiasReservedBits)
    );
    // Special bit on a normal bias.
    assert!(matches!(
        AerWord::decode((1 << 31) | (0x8000 << 7) | 3),
        Err(AerWordError::BadSpecialForm { id: 3, .. })
    ));
    let err = decode_words(&[0, 1, 133_200]).err();
    assert_eq!(err.as_ref().map(|e| e.index), Some(2));
    assert_eq!(
        err.map(|e| e.to_string()),
        Some(
            "AER word 2 (0x00020850): address 133200 is outside the ROLLS input address map".into()
        )
    );
}

#[test]
fn out_of_range_fields_do_not_encode() {
    assert!(
        AerWord::Stimulus {
            row: 520,
            neuron: 0
        }
        .encode()
        .is_err()
    );
    let bias = |id, coarse, fine| AerWord::Bias {
        id,
        code: BiasCode {
            coarse,
            fine,
            high: true,
            ntype: true,
            cascode: false,
            enable: true,
        },
    };
    assert!(bias(67, 0, 0).encode().is_err());
    assert!(bias(3, 8, 0).encode().is_err());
    assert!(bias(65, 1, 0).encode().is_err());
    assert!(bias(65, 0, 64).encode().is_err());
    assert_eq!(
        AerWord::Mux { select: 0 }.bias_bits23(),
        Err(AerWordError::NotABias)
    );
}

fn arb_word() -> impl Strategy<Value = AerWord> {
    let stp = prop::sample::select(StpLatch::ALL.to_vec());
    let ltp = prop::sample::select(LtpLatch::ALL.to_vec());
    let dpi = prop::sample::select(Dpi::ALL.to_vec());
    let normal_bias = (0u8..65, 0u8..8, any::<u8>(), any::<[bool; 4]>()).prop_map(
        |(id, coarse, fine, [high, ntype, cascode, enable])| AerWord::Bias {
            id,
            code: BiasCode {
                coarse,
                fine,
                high,
                ntype,
                cascode,
                enable,
            },
        },
    );
    let special_bias = (65u8..67, 0u8..64, any::<[bool; 4]>()).prop_map(
        |(id, fine, [high, ntype, cascode, enable])| AerWord::Bias {
            id,
            code: BiasCode {
                coarse: 0,
                fine,
                high,
                ntype,
                cascode,
                enable,
            },
        },
    );
    prop_oneof![
        (0u16..520, any::<u8>()).prop_map(|(row, neuron)| AerWord::Stimulus { row, neuron }),
        (stp, any::<bool>(), any::<u8>(), any::<u8>()).prop_map(|(latch, value, pre, post)| {
            AerWord::StpLatch {
                latch,
                value,
                pre,
                post,
            }
        }),
        (ltp, any::<bool>(), any::<u8>(), any::<u8>()).prop_map(|(latch, value, pre, post)| {
            AerWord::LtpLatch {
                latch,
                value,
                pre,
                post,
            }
        }),
        (any::<bool>(), any::<u8>(), any::<u8>()).prop_map(|(high, pre, post)| AerWord::LtpState {
            high,
            pre,
            post
        }),
        (any::<u8>(), any::<u8>())
            .prop_map(|(row, neuron)| AerWord::MonitorSynapse { row, neuron }),
        (dpi, any::<u8>()).prop_map(|(dpi, neuron)| AerWord::MonitorDpi { dpi, neuron }),
        Just(AerWord::ResetAssert),
        Just(AerWord::ResetDeassert),
        any::<u8>().prop_map(|neuron| AerWord::SetTau1 { neuron }),
        Just(AerWord::ResetTau2Assert),
        Just(AerWord::ResetTau2Deassert),
        any::<u8>().prop_map(|neuron| AerWord::MonitorMembrane { neuron }),
        any::<u8>().prop_map(|select| AerWord::Mux { select }),
        normal_bias,
        special_bias,
    ]
}

proptest! {
    #[test]
    fn decode_inverts_encode(w in arb_word()) {
        let x = w.encode();
        prop_assert!(x.is_ok());
        let x = x.unwrap_or_default();
        prop_assert_eq!(AerWord::decode(x), Ok(w));
        // Non-bias words are 22-bit addresses.
        if !matches!(w, AerWord::Bias { .. }) {
            prop_assert!(x < 1 << 22);
        }
    }

    #[test]
    fn every_accepted_word_reencodes_to_itself(x in any::<u32>()) {
        if let Ok(w) = AerWord::decode(x) {
            prop_assert_eq!(w.encode(), Ok(x));
        }
    }

    #[test]
    fn accepted_addresses_reencode(x in 0u32..(1 << 22)) {
        if let Ok(w) = AerWord::decode(x) {
            prop_assert_eq!(w.encode(), Ok(x));
        }
    }
}
