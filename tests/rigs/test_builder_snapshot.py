"""The MJCF text of every carriage configuration is byte-identical to its recorded SHA-256.

Recorded before :func:`vlab.rigs.builder.build_carriage_mjcf` was split into
one function per element kind: a refactoring of the builder must not change
one byte of the composed MJCF (sections 3.2-3.3 of the reference, Figure
3.4), nor the mesh assets or the part names of the layout.
"""

import hashlib

import pytest

from vlab.rigs.builder import build_carriage_mjcf
from vlab.rigs.configs import CONFIGS, discrepancy_rig
from vlab.rigs.specimens import SPECIMENS

#: the discrepancy rig with each hidden effect switched on (docs/discrepancy.md)
EFFECTS = {
    "coulomb": {"coulomb_N": (5.0, 0.0, 3.0)},
    "hardening": {"hardening_N_m3": (0.0, 2e9, 0.0, 0.0)},
    "backlash": {"backlash_m": (0.0, 0.0, 1e-3, 0.0)},
    "hysteresis": {"hysteresis_k_N_m": (0.0, 2e4, 0.0, 0.0),
                   "hysteresis_fy_N": (0.0, 50.0, 0.0, 0.0)},
    "gap+": {"gap_m": (-1.0, 2e-3, -1.0), "gap_k_N_m": 1e6, "gap_side": 1},
    "gap-": {"gap_m": (1e-3, -1.0, -1.0), "gap_k_N_m": 5e5, "gap_side": -1},
    "gap0": {"gap_m": (-1.0, -1.0, 3e-3), "gap_k_N_m": 2e6, "gap_side": 0},
}


def _configs():
    out = {name: build() for name, build in CONFIGS.items()}
    out.update({name: build() for name, (build, _) in SPECIMENS.items()})
    out["spring_test_600"] = SPECIMENS["spring_test"][0](600e3, hardening_N_m3=1e9)
    out.update({f"discrepancy_rig[{k}]": discrepancy_rig(**kw) for k, kw in EFFECTS.items()})
    return out


def _digest(cfg, meshes: bool) -> str:
    xml, assets, lay = build_carriage_mjcf(cfg, meshes=meshes)
    h = hashlib.sha256(xml.encode())
    for name in sorted(assets):
        h.update(name.encode() + hashlib.sha256(assets[name]).digest())
    parts = (lay.nodes, lay.carriages, lay.actuators, lay.springs, lay.hysteresis, lay.stops,
             {b: [n for n, _ in v] for b, v in lay.meshes.items()},
             None if lay.gap is None else {k: v for k, v in lay.gap.items() if k != "spec"})
    h.update(repr(parts).encode())
    return h.hexdigest()


#: (config, meshes) -> SHA-256 of the XML, the mesh assets and the layout names
RECORDED = {
    "discrepancy_rig|False": "b9a8a678520496a2614e461357d5c553bd6516a28feb5047ae86192570283b11",
    "discrepancy_rig|True": "3fb966caffeb1ecf5c28f62ce780a45efd25b00be81720a73944b9fe75333ad7",
    "discrepancy_rig[backlash]|False":
        "752da04aa1125fd87471e785a4ac1ca0f3387df1cee612579a9a9701cc63f3b8",
    "discrepancy_rig[backlash]|True":
        "6e26a2ef5e37e72f25fb53dbe0d4c91988fb5c52e201b31c167583a14d16eaa0",
    "discrepancy_rig[coulomb]|False":
        "5fd7060e9292a5e263d97d70e0288c5db1c4eee09441ea201e653309fb10efd3",
    "discrepancy_rig[coulomb]|True":
        "993d4d4129dd6390661aa91e072feeb226da96340f35272a128f8107d8d3448e",
    "discrepancy_rig[gap+]|False":
        "7e09911eb31dab18676edc5c0f27f4c59cf20272829114cb9b74cd7064d6883c",
    "discrepancy_rig[gap+]|True":
        "df1715ecf80e2b2541efe5b0a69fe071700e3564d0b18ba1ae3e0df072d198e6",
    "discrepancy_rig[gap-]|False":
        "4dc560fa5205e6ed15206f84598ac236617148af5d5b4eb42e0492ce33e672b5",
    "discrepancy_rig[gap-]|True":
        "cbc9ba5f38338d9c80ff52c2009b48cdaac1c16e01cbf685b30701da980760ec",
    "discrepancy_rig[gap0]|False":
        "bd5f99c702c5cdcc7c7cd50efb9716149cc834363c8b40d7388a6edb811a3a34",
    "discrepancy_rig[gap0]|True":
        "38c0f9aef0d780b8a62c7c2e0edc3b6bf8194c0878ba59ba52ef4cb6c76c5a0b",
    "discrepancy_rig[hardening]|False":
        "b98a155bbc906ee7bcec571bcd18f4cb43bef264659117bf6085edb5c09a20e4",
    "discrepancy_rig[hardening]|True":
        "2567f448901cff448facced2db9a5f432d6a08abe2d6883e9353ef9f21f8ee29",
    "discrepancy_rig[hysteresis]|False":
        "3dada5816b25eb68b917c4a066b11b37308b7781ceeb910dee48682e735b29d5",
    "discrepancy_rig[hysteresis]|True":
        "e15f756af6999fd7ba07742b946616fe080abede4e76496f6bbf425e56c1f2ff",
    "dof10_physical|False": "ed0cdc66f64a29cad3dbe14406b5c9692b40bbae62624ca01a91f52945538aa2",
    "dof10_physical|True": "67cce7f9d6b0d508beb5971e4e480f902f68359aacf789d70da44353a5f8de81",
    "figure_3_6|False": "98dc1239c85c715c44393e3ef8e400343968ea80d58f8f48327a53e9ea9e3fa9",
    "figure_3_6|True": "7edce30a9f6c1f9f0b27ec60d36875f5b23363b4b381da608cdf4059407e8b7f",
    "opposed_sdof|False": "7d93ea2a8a2bf435437221b275817701bf82c6b71ce504f66f1c322c2d20c6cf",
    "opposed_sdof|True": "d4f66176d77637e31f20625adcfc3eeba8d292fffe48d605c6ffe9a80191509b",
    "preliminary_3_3|False": "e2a2bf9c21d6de6f1de04ee0b496e4d88f4ed9b148895a3384764e82e935f0ee",
    "preliminary_3_3|True": "b7fadf1797ec7519c5cac0c9170b03d339dff98035b75deab713a1a676952ac8",
    "preliminary_3_3_emulated|False":
        "2798e7ac5c00baaab2986715e48f1e8904e2c51f5fc0a352a4a13d2add593b6a",
    "preliminary_3_3_emulated|True":
        "294b6dd7081b2740154cfecc4fb3f2cace58a1e69827f33797e679e05d2166dc",
    "sdof|False": "2becfede874985077c69e8765e2e6d115fab8a428a5d58b3240cdeea3e4b8a11",
    "sdof|True": "8ac4a0e762562ee603668186bcf7eb5f50b4297c662c8a931241993943b783ed",
    "spring_test|False": "ade52e02526da92363a2f13480c3d3cc3d99bf0a5940cbf5ad96bab686d62fe6",
    "spring_test|True": "a131cca99b86403748e4946a1e14cb74fc25d26ca28b4a0c6ff293909b2e48a6",
    "spring_test_600|False": "5e12f1cc1c4076489429d6edee9f9dfe6a086735a0430557f13f558bf2c99b07",
    "spring_test_600|True": "6cedb46a4f666d3f212821b8241f243fe9eee34bc8a521cb57345775e3ffedd4",
    "test_a|False": "29fb47473a2dac2dfdae9ff0e4a3b7063e42778daba2625cfa66424156e38481",
    "test_a|True": "53bf085db849c27f9391e2c76eeb1a83efe927147f61fe8f6e36f37836e4e636",
    "test_b|False": "a342d45bcc5e7af701b7ea6321423883fb94989cb517ae3d3321db4ba6321d4e",
    "test_b|True": "23527732432c4b8ac2bc84583927f24d21f3b65a564b9d2511a0118ad66f99cd",
    "test_c|False": "e715bd297f16f51eb59a480b4214c2e2bb2636513d482f813f964a41f301c46b",
    "test_c|True": "6537567f18e0b1ff2565850b438dbb14943f7f7814b2ddaf66d3583daf1f1639",
    "three_carriage|False": "5202f3a57cc72744851795a1332d37a7c7deafabaf163ca5e47ecc1eb243c127",
    "three_carriage|True": "db62567b1d4ce66e44c1ad350f8ccf7439d4fefed48635c98da6d5dc97ff7e41",
}


@pytest.mark.parametrize("meshes", [False, True])
@pytest.mark.parametrize("name", sorted(_configs()))
def test_mjcf_is_byte_identical_to_the_recorded_digest(name, meshes):
    assert _digest(_configs()[name], meshes) == RECORDED[f"{name}|{meshes}"]
