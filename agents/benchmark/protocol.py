"""The evaluation protocol (version :data:`PROTOCOL_VERSION`, ``agents/protocol.md``) and its cases."""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

PROTOCOL_VERSION = "1.0"


@dataclass(frozen=True)
class Protocol:
    """The evaluation protocol (version :data:`PROTOCOL_VERSION`; see ``agents/protocol.md``)."""

    version: str = PROTOCOL_VERSION
    env_id: str = "flutter_env/FinFlutter-LightFriction-v0"
    #: flight speeds of the release runs [m/s] (linear flutter speed: 767 m/s)
    speeds: tuple[float, ...] = (
        600.0,
        650.0,
        700.0,
        725.0,
        750.0,
        775.0,
        800.0,
        825.0,
        850.0,
        875.0,
        900.0,
        925.0,
        950.0,
        975.0,
        1000.0,
        1025.0,
        1050.0,
        1075.0,
        1100.0,
    )
    delta0_deg: tuple[float, ...] = (0.5, 1.0, 2.0)
    freeplay_deg: tuple[float, ...] = (0.1, 0.2, 0.5)
    seeds: tuple[int, ...] = (0, 1, 2)
    #: episode length [s] and the final window [s] that is classified
    duration: float = 2.0
    window: float = 0.5
    #: white noise on the measured angles [deg] (the only thing the seeds change for release runs)
    sensor_noise_deg: float = 0.005
    #: a run oscillates if it diverged or its final amplitude A >= lco_threshold·e
    lco_threshold: float = 0.1
    #: headline condition (δ0, e) [deg]
    reference: tuple[float, float] = (1.0, 0.2)
    #: release-run friction/electrical power is averaged over speeds <= this [m/s]
    power_speed_max: float = 750.0
    #: guidance (tracking) runs, all below the linear flutter speed (the sheet's cost in service):
    #: speeds, profiles, amplitude, freeplay
    guidance_speeds: tuple[float, ...] = (650.0, 700.0, 750.0)
    guidance_profiles: tuple[str, ...] = ("steps", "sines")
    guidance_amplitude_deg: float = 2.0
    guidance_freeplay_deg: float = 0.2
    #: speeds whose A/e goes into the markdown table
    table_speeds: tuple[float, ...] = (850.0, 900.0, 950.0, 1000.0)
    #: (speed, δ0, e) of the example time histories
    examples: tuple[tuple[float, float, float], ...] = ((850.0, 1.0, 0.2), (950.0, 1.0, 0.2))
    reduced: bool = False

    def to_dict(self) -> dict:
        return asdict(self)


def reduced_protocol(**changes) -> Protocol:
    """A small version of the protocol for tests and quick checks (not for reporting)."""
    p = Protocol(
        speeds=(700.0, 850.0, 950.0),
        delta0_deg=(1.0,),
        freeplay_deg=(0.2,),
        seeds=(0,),
        duration=0.6,
        window=0.3,
        guidance_speeds=(750.0,),
        guidance_profiles=("steps",),
        table_speeds=(850.0, 950.0),
        examples=((850.0, 1.0, 0.2),),
        reduced=True,
    )
    return replace(p, **changes)


def release_cases(protocol: Protocol) -> list[dict]:
    """Every (speed, δ0, e, seed) release run of the protocol."""
    cases = []
    for s_i, seed in enumerate(protocol.seeds):
        for d0 in protocol.delta0_deg:
            for e in protocol.freeplay_deg:
                for v in protocol.speeds:
                    cases.append(
                        {
                            "kind": "release",
                            "speed": float(v),
                            "delta0_deg": float(d0),
                            "freeplay_deg": float(e),
                            "seed_index": s_i,
                            "seed": 100_000 * int(seed) + len(cases),
                        }
                    )
    return cases


def guidance_cases(protocol: Protocol) -> list[dict]:
    """Every (speed, profile, seed) guidance-tracking run (released from δ0 = 0)."""
    cases = []
    for s_i, seed in enumerate(protocol.seeds):
        for prof in protocol.guidance_profiles:
            for v in protocol.guidance_speeds:
                cases.append(
                    {
                        "kind": "guidance",
                        "speed": float(v),
                        "delta0_deg": 0.0,
                        "freeplay_deg": protocol.guidance_freeplay_deg,
                        "guidance": prof,
                        "seed_index": s_i,
                        "seed": 100_000 * int(seed) + 50_000 + len(cases),
                    }
                )
    return cases
