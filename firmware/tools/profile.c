/*
 * profile.c: the pieces of one tick, timed in simavr (benchmarks/avr_tick_profile.py).
 * Each piece runs between a rise and a fall of the timing pin (D5), as the board's tick
 * does; the emulator counts the cycles between the edges. The inputs are volatile, so the
 * compiler cannot fold them away: a healthy sample at A/D code 2900 and 0.36 A (the safety
 * rules also at the support's and the face's code, where their band tests apply). With a
 * fixed-point export the position, the update and the D/A code are the integer ones.
 */
#include <avr/io.h>

#include "fw.h"
#include "maglev_rig.h"

#define PIN_TIMING _BV(PD5)
#define TIMED(expr)             \
    do {                        \
        PORTD |= PIN_TIMING;    \
        expr;                   \
        PORTD &= (uint8_t)~PIN_TIMING; \
    } while (0)

#define REPEATS 4u

static fw_state fw;
volatile uint16_t code_in = 2900;
volatile float amps_in = 0.36f, a_in = 1.2345f, b_in = 2.345f;
volatile float sink;
volatile uint16_t sink16;
#ifdef MC_FIXED
volatile int32_t y_q = 206158430L; /* 1.5 mm in counts of 2^-37 m */
volatile int32_t amps_q = 12079596L; /* 0.36 A in counts of 2^-25 A */
volatile int32_t sink32;
#endif

int main(void)
{
    DDRD = PIN_TIMING;
    fw_init(&fw, FW_POWER_ON);
    fw.running = 1;
    fw.configured = 1;
    fw.mode = FW_ONBOARD;
    fw.setpoint = 1.5e-3f;
#ifdef MC_FIXED
    fw.setpoint_q = y_q;
#endif
    fs_state safety;
    fs_init(&fw_limits, &safety);
    mc_state ctrl;
    mc_reset(&ctrl, 1.0e-3f);
    float write;
    /* codes at the stops with 0.36 A held (the rules' band tests, no trip) */
    const uint16_t support_code = (uint16_t)(fw_limits.support_code + 0.5f);
    const uint16_t face_code = (uint16_t)(fw_limits.face_code + 0.36f * fw_limits.face_slope);
    for (uint8_t rep = 0; rep < REPEATS; rep++) {
        TIMED(sink = a_in * b_in);
        TIMED(sink = a_in + b_in);
        TIMED(sink = a_in / b_in);
#ifdef MC_FIXED
        TIMED(sink32 = fw_position_q(code_in));
        TIMED(sink32 = mc_update_q(&ctrl, y_q, y_q));
#else
        TIMED(sink = fw_position(code_in));
        TIMED(sink = (float)mc_update(&ctrl, (mc_real)1.5e-3f, (mc_real)1.5e-3f));
#endif
        TIMED(sink16 = fs_check(&fw_limits, &fw_stops, &safety, code_in, amps_in,
                                MR_SAMPLE_TIME, &write));
        TIMED(sink16 = fs_check(&fw_limits, &fw_stops, &safety, support_code, amps_in,
                                MR_SAMPLE_TIME, &write));
        TIMED(sink16 = fs_check(&fw_limits, &fw_stops, &safety, face_code, amps_in,
                                MR_SAMPLE_TIME, &write));
#ifdef MC_FIXED
        TIMED(sink16 = fw_dac_code_q(amps_q));
#else
        TIMED(sink16 = fw_dac_code(amps_in));
#endif
        TIMED(sink16 = fw_tick(&fw, code_in, 0));
    }
    for (;;) {
    }
}
