"""Simulated Decawave DW1000 (DWM1000 module): frame timing, DS-TWR, ranging errors.

Frame duration (DW1000 user manual frame model)::

    T = (preamble + SFD) T_shr + 21 T_phr + (8 L + 48 ceil(8 L / 330)) T_data

with PRF 64 MHz: ``T_shr = 1018 ns``; 110 kbps: ``T_phr = T_data = 8206 ns``; 6.8 Mbps:
``T_phr = 1026 ns``, ``T_data = 129 ns`` (48 Reed-Solomon parity bits per 330 data bits). Ranging
runs at 110 kbps with a 1024-symbol preamble and 64-symbol SFD: POLL (12 B) 2.462 ms, RESP (15 B)
2.659 ms, FINAL (24 B) 3.249 ms. Data runs at 6.8 Mbps with a 128-symbol preamble; a data frame
carries 12 B of header + CRC around its payload (<= 1023 B in all).

Double-sided two-way ranging with the node as initiator (FWF Sec. 4.2): the node sends POLL,
receives RESP, sends FINAL; the localisation unit computes the time of flight with the
asymmetric formula, robust to clock offsets::

    ToF = (Ra Rb - Da Db) / (Ra + Rb + Da + Db)

(Ra, Da: initiator's round and reply times; Rb, Db: responder's), each interval measured in the
device's own clock (offset in ppm). Reply delays are Decawave's example values (in UWB
microseconds of 1.0256 us): POLL_TX -> RESP_RX turn-on 150, POLL_RX -> RESP_TX 2600,
RESP_RX -> FINAL_TX 3100, giving per exchange 5.711 ms TX, 2.710 ms RX and 0.675 ms idle on the
node. Seconds and metres throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from uwbloc._validation import check_choice, check_int, check_positive_scalar

__all__ = [
    "SPEED_OF_LIGHT_M_S",
    "TIMESTAMP_TICK_M",
    "UWB_US_S",
    "DataRate",
    "DsTwrTimeline",
    "RangingErrorModel",
    "data_frame_duration_s",
    "ds_twr_timeline",
    "ds_twr_tof_s",
    "frame_duration_s",
    "measure_range_m",
    "shr_duration_s",
    "ss_twr_tof_s",
]

SPEED_OF_LIGHT_M_S = 299_792_458.0
#: One "UWB microsecond", the DW1000's delayed-TX time unit (499.2 MHz x 512 ticks).
UWB_US_S = 1.0256e-6
#: One tick of the DW1000's 40-bit timestamps (1 / (128 x 499.2 MHz) = 15.65 ps, DW1000 User
#: Manual Sec. 3.3), as a distance: the finest a range is ever resolved, ~4.7 mm.
TIMESTAMP_TICK_M = SPEED_OF_LIGHT_M_S / (128 * 499.2e6)
_T_SHR_S = 1018e-9
_RATES = {"110k": (8206e-9, 8206e-9), "6.8M": (1026e-9, 129e-9)}
_SFD = {"110k": 64, "6.8M": 8}
#: "110k" (ranging) or "6.8M" (data).
DataRate = Literal["110k", "6.8M"]

#: Frame lengths (bytes, header and CRC included) of the DS-TWR messages.
POLL_BYTES, RESP_BYTES, FINAL_BYTES = 12, 15, 24
#: Header + CRC around a data payload; the longest (extended) DW1000 frame.
DATA_OVERHEAD_BYTES, MAX_FRAME_BYTES = 12, 1023
RANGING_PREAMBLE_SYMBOLS, DATA_PREAMBLE_SYMBOLS = 1024, 128


def frame_duration_s(
    frame_bytes: int, rate: DataRate = "110k", preamble_symbols: int = 1024
) -> float:
    """Air time of a frame of ``frame_bytes`` (header and CRC included)."""
    check_choice(rate, "rate", tuple(_RATES))
    n = check_int(frame_bytes, "frame_bytes", minimum=1)
    pre = check_int(preamble_symbols, "preamble_symbols", minimum=16)
    t_phr, t_data = _RATES[rate]
    bits = 8 * n
    return (pre + _SFD[rate]) * _T_SHR_S + 21 * t_phr + (bits + 48 * math.ceil(bits / 330)) * t_data


def data_frame_duration_s(payload_bytes: int) -> float:
    """Air time of one 6.8 Mbps data frame carrying ``payload_bytes`` (<= 1011)."""
    n = check_int(payload_bytes, "payload_bytes", minimum=0)
    if n + DATA_OVERHEAD_BYTES > MAX_FRAME_BYTES:
        raise ValueError(
            f"`payload_bytes` must be <= {MAX_FRAME_BYTES - DATA_OVERHEAD_BYTES} per frame, got {n}"
        )
    return frame_duration_s(n + DATA_OVERHEAD_BYTES, "6.8M", DATA_PREAMBLE_SYMBOLS)


def _shr_s(rate: DataRate, preamble_symbols: int) -> float:
    """Start of frame to RMARKER (end of SFD): where DW1000 timestamps are taken."""
    return (preamble_symbols + _SFD[rate]) * _T_SHR_S


@dataclass(frozen=True)
class DsTwrTimeline:
    """Node-side timing of one DS-TWR exchange (node = initiator), from POLL start.

    Attributes are in seconds: the node's transmit, receive and idle time, the total, and the
    interval triple each side measures (true time, before clock offsets). ``tx_payload_s`` and
    ``rx_payload_s`` are the parts of ``tx_s`` and ``rx_s`` after the synchronisation header (PHR
    and data): the DW1000 draws a different current there than in the preamble (datasheet).
    """

    poll_s: float
    resp_s: float
    final_s: float
    rx_on_early_s: float
    total_s: float
    tx_s: float
    rx_s: float
    idle_s: float
    round_a_s: float
    reply_a_s: float
    round_b_s: float
    reply_b_s: float
    tx_payload_s: float = 0.0
    rx_payload_s: float = 0.0

    @property
    def resp_rx_start_s(self) -> float:
        """When the node's receiver turns on for RESP."""
        return self.poll_s + self.rx_on_early_s


def ds_twr_timeline(
    *,
    poll_to_resp_rx_us: float = 150.0,
    poll_rx_to_resp_tx_us: float = 2600.0,
    resp_rx_to_final_tx_us: float = 3100.0,
    tof_s: float = 0.0,
) -> DsTwrTimeline:
    """Node timeline of DS-TWR with delays in UWB microseconds (Decawave's example values).

    The delays are RMARKER to RMARKER (POLL_RX -> RESP_TX, RESP_RX -> FINAL_TX) and end of POLL
    to receiver on (POLL_TX -> RESP_RX). ``tof_s`` shifts the received frames.
    """
    shr = _shr_s("110k", RANGING_PREAMBLE_SYMBOLS)
    poll = frame_duration_s(POLL_BYTES)
    resp = frame_duration_s(RESP_BYTES)
    final = frame_duration_s(FINAL_BYTES)
    reply_b = poll_rx_to_resp_tx_us * UWB_US_S
    reply_a = resp_rx_to_final_tx_us * UWB_US_S
    rx_on = poll + _rx_turn_on_s(poll_to_resp_rx_us)
    poll_marker = shr
    resp_marker = poll_marker + tof_s + reply_b + tof_s  # as seen by the node
    resp_start = resp_marker - shr
    resp_end = resp_start + resp
    final_start = resp_marker + reply_a - shr
    total = final_start + final
    rx = resp_end - rx_on
    tx = poll + final
    return DsTwrTimeline(
        poll_s=poll,
        resp_s=resp,
        final_s=final,
        rx_on_early_s=rx_on - poll,
        total_s=total,
        tx_s=tx,
        rx_s=rx,
        idle_s=total - tx - rx,
        round_a_s=resp_marker - poll_marker,
        reply_a_s=reply_a,
        round_b_s=reply_a + 2.0 * tof_s,
        reply_b_s=reply_b,
        tx_payload_s=(poll - shr) + (final - shr),
        rx_payload_s=resp - shr,
    )


def shr_duration_s(rate: DataRate = "110k", preamble_symbols: int = 1024) -> float:
    """Air time of a frame's synchronisation header (preamble + SFD)."""
    check_choice(rate, "rate", tuple(_RATES))
    return _shr_s(rate, check_int(preamble_symbols, "preamble_symbols", minimum=16))


def _rx_turn_on_s(poll_to_resp_rx_us: float) -> float:
    """Receiver turn-on delay after the end of POLL, in seconds."""
    return (
        check_positive_scalar(poll_to_resp_rx_us, "poll_to_resp_rx_us", allow_zero=True) * UWB_US_S
    )


def ds_twr_tof_s(round_a: float, reply_a: float, round_b: float, reply_b: float) -> float:
    """Asymmetric DS-TWR time of flight ``(Ra Rb - Da Db) / (Ra + Rb + Da + Db)``."""
    return (round_a * round_b - reply_a * reply_b) / (round_a + round_b + reply_a + reply_b)


def ss_twr_tof_s(round_a: float, reply_b: float) -> float:
    """Single-sided TWR time of flight ``(Ra - Db) / 2`` (sensitive to clock offsets)."""
    return 0.5 * (round_a - reply_b)


@dataclass(frozen=True)
class RangingErrorModel:
    """Errors of one DS-TWR range.

    Attributes
    ----------
    sigma_m : float
        Gaussian range noise (FWF: 0.1 m, the DWM1000 datasheet precision).
    antenna_delay_residual_m : float
        Per-device-pair bias left after antenna-delay calibration (default antenna delay 16436
        units of 15.65 ps, ~257 ns; the residual is what calibration leaves), metres.
    nlos_bias_m : float
        Bias added to ranges flagged NLOS (FWF Sec. 6: a person in the way adds ~0.5 m).
    clock_offset_ppm : (float, float)
        Clock offsets of the initiator (node) and the responder (drone), ppm.
    max_range_m : float
        Beyond this slant range no exchange completes (150 m LOS at 110 kbps).
    """

    sigma_m: float = 0.1
    antenna_delay_residual_m: float = 0.0
    nlos_bias_m: float = 0.5
    clock_offset_ppm: tuple[float, float] = (0.0, 0.0)
    max_range_m: float = 150.0


def measure_range_m(
    true_range_m: float,
    model: RangingErrorModel,
    rng: np.random.Generator,
    *,
    nlos: bool = False,
    single_sided: bool = False,
) -> float:
    """One simulated range: DS-TWR intervals under clock offsets, plus noise and biases."""
    tof = true_range_m / SPEED_OF_LIGHT_M_S
    t = ds_twr_timeline(tof_s=tof)
    ea, eb = (1.0 + p * 1e-6 for p in model.clock_offset_ppm)
    # Each side measures its intervals with its own clock.
    ra, da = t.round_a_s * ea, t.reply_a_s * ea
    rb, db = t.round_b_s * eb, t.reply_b_s * eb
    est = ss_twr_tof_s(ra, db) if single_sided else ds_twr_tof_s(ra, da, rb, db)
    value = est * SPEED_OF_LIGHT_M_S + model.antenna_delay_residual_m
    value += model.sigma_m * float(rng.standard_normal())
    if nlos:
        value += model.nlos_bias_m
    return max(value, 0.0)
