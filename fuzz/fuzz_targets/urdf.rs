//! The URDF loader (`poe --urdf FILE`): `poe_io::urdf::load_str` with the default base and tip
//! (poe's position-aware reader: roxmltree, then urdf-rs's types).
//!
//! Oracle: no panic; a document nested deeper than `MAX_XML_DEPTH` is the nesting error; any
//! other error has a one-line message; an accepted model has 1..=16 joints, one name per joint,
//! a finite forward kinematics at θ = 0, and a URDF export (`to_urdf`, what the MCAP attachment
//! holds) that loads back to the same number of joints.
#![no_main]

use libfuzzer_sys::fuzz_target;
use poe_core::Data;
use poe_io::input::{MAX_XML_DEPTH, check_xml_depth};
use poe_io::urdf::{load_str, to_urdf};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let too_deep = check_xml_depth(text).is_err();
    let loaded = match load_str(text, None, None) {
        Ok(loaded) => loaded,
        Err(e) => {
            let message = e.to_string();
            assert!(!message.is_empty() && !message.contains('\n'), "message {message:?}");
            if too_deep {
                assert!(message.contains(&format!("nested deeper than {MAX_XML_DEPTH} levels")), "{message}");
            }
            return;
        }
    };
    assert!(!too_deep, "a document nested deeper than {MAX_XML_DEPTH} levels was accepted");
    let model = &loaded.model;
    let n = model.dof();
    assert!((1..=16).contains(&n), "{n} joints");
    assert_eq!(loaded.joint_names.len(), n);
    let mut data = Data::new(model);
    let t = model.fk_space(&mut data, &vec![0.0; n]).expect("fk at zero");
    assert!(t.to_homogeneous().iter().all(|x| x.is_finite()), "non-finite FK at θ = 0");
    let exported = to_urdf(model, &loaded.robot_name);
    match load_str(&exported, None, None) {
        Ok(back) => assert_eq!(back.model.dof(), n, "the exported URDF has another joint count"),
        Err(e) => panic!("the exported URDF does not load: {e}\n{exported}"),
    }
});
