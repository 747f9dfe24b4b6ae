/*
 * fw.h: the portable firmware core: the per-sample step, the host link, the run state.
 * No registers here: a board layer (firmware/avr, firmware/stm32f4, firmware/host) calls
 *   fw_tick()     from its 1 kHz timer interrupt, with the sample's A/D code, and writes
 *                 the D/A code it returns;
 *   fw_handle()   from its main loop, interrupts off, for each message mp_rx_byte() gives;
 *   fw_reply(), fw_take_record(), fw_record_frame() from its main loop, to build the
 *                 frames the UART sends.
 * With a fixed-point export (MC_FIXED) the onboard path is integers from the A/D code to
 * the D/A code: the position table gives y in the export's format, mc_update_q the command
 * in its format, fw_dac_code_q the D/A code; the safety rules get the command in float,
 * converted once.
 * Two modes: onboard (the exported controller runs here, the host streams set-points)
 * and host (this board does I/O only: it sends each reading and applies the host's
 * command at the next tick, and writes 0 A when no command came for
 * MR_HOST_TIMEOUT_PERIODS periods).
 */
#ifndef MAGLEV_FW_H
#define MAGLEV_FW_H

#include <stdint.h>

#include "maglev_controller.h"
#include "protocol.h"
#include "safety.h"

/* The board's id in the hello reply; a board layer's build sets it. */
#ifndef FW_BOARD
#define FW_BOARD 0 /* the host build */
#endif
enum fw_board { FW_BOARD_HOST = 0, FW_BOARD_ATMEGA328P = 1, FW_BOARD_STM32F4 = 2 };

enum fw_mode { FW_ONBOARD = 0, FW_HOST = 1 };
enum fw_reset { FW_POWER_ON = 0, FW_WATCHDOG_RESET = 1 };

/* Telemetry flag bits (docs/protocol.md). */
#define FW_FLAG_RUNNING 0x01u
#define FW_FLAG_CONTROL 0x02u
#define FW_FLAG_CLAMPED 0x04u
#define FW_FLAG_OVERRUN 0x08u
#define FW_FLAG_HELD 0x10u

/* Records the tick can queue before the main loop sends them: the main loop may miss a
 * period when the tick takes most of it. */
#define FW_RECORDS 8u

/* One sample's telemetry, handed from the tick to the main loop. */
typedef struct {
    uint8_t type; /* MP_TELEMETRY, or MP_READING in host mode */
    uint32_t sample;
    uint16_t adc_code;
    float command; /* A, as written */
    uint16_t dac_code;
    uint8_t flags;
    uint8_t stop_reason;
} fw_record;

typedef struct {
    /* configuration, set by fw_handle */
    uint8_t mode;
    uint8_t configured;
    uint8_t running;
    uint32_t control_start; /* sample index of the first controller update */
    uint32_t n_samples;     /* samples of a run, 0: until stopped */
    float setpoint;         /* m */
    float next_setpoint;    /* m, from sample next_from on */
#ifdef MC_FIXED
    int32_t setpoint_q, next_setpoint_q; /* the same in counts of 2^-MC_FRAC_Y m */
#endif
    uint32_t next_from;
    /* the run, advanced by fw_tick */
    uint32_t k;
    uint8_t stop_reason;
    mc_state ctrl;
    fs_state safety;
    float host_command;     /* A, the host's command for the last reading */
    uint8_t host_fresh;     /* a command arrived since the last tick */
    uint8_t host_missing;   /* consecutive ticks without one */
    uint16_t overruns;
    uint16_t cycles_max;    /* the board's longest tick, CPU cycles */
    fw_record records[FW_RECORDS]; /* from the tick to the main loop, oldest first */
    uint8_t record_head, record_count;
    /* the link: main loop only */
    mp_rx rx;
    uint16_t tx_seq;
    uint8_t last_reset;
    uint8_t ack_status;     /* of the last ack: 0 accepted, 1 rejected */
} fw_state;

/* The rig's safety limits and stop bands (maglev_rig.h), as fw_tick checks them. */
extern const fs_limits fw_limits;
extern const fs_stops fw_stops;

void fw_init(fw_state *fw, uint8_t last_reset);

/* One sample (interrupt context): adc_code is the sample's reading, late_periods the
 * whole periods missed before it. Returns the D/A code to write now. */
uint16_t fw_tick(fw_state *fw, uint16_t adc_code, uint8_t late_periods);

/* The board's cycle count of the tick that just ended (for the stats message). */
void fw_note_cycles(fw_state *fw, uint16_t cycles);

/* Apply one received message (main loop, interrupts off); returns the type of the
 * reply to send (0: none). */
uint8_t fw_handle(fw_state *fw, const mp_msg *msg);

/* Build the reply of fw_handle (main loop, interrupts on) into out[MP_MAX_WIRE]. */
uint8_t fw_reply(fw_state *fw, uint8_t type, const mp_msg *msg, uint8_t *out);

/* Take the oldest queued telemetry record, if any (main loop, interrupts off). */
uint8_t fw_take_record(fw_state *fw, fw_record *out);

/* One record as a frame into out[MP_MAX_WIRE]. */
uint8_t fw_record_frame(fw_state *fw, const fw_record *rec, uint8_t *out);

/* The D/A code of a current command, A (the rig's amplifier scaling and D/A). */
uint16_t fw_dac_code(float amps);

/* The calibrated position of an A/D code, m. */
float fw_position(uint16_t adc_code);

#ifdef MC_FIXED
/* The same in counts of 2^-MC_FRAC_Y m, as mc_update rounds the simulator's position. */
int32_t fw_position_q(uint16_t adc_code);

/* The D/A code of a command in counts of 2^-MC_FRAC_U A, in integers: fw_dac_code's
 * floor(amps * gain + offset) within 2^-15 of a code, for a command within MC_U_MIN..MAX. */
uint16_t fw_dac_code_q(int32_t amps_q);

/* A command in counts of 2^-MC_FRAC_U A as a float, A (exact for |counts| < 2^24). */
float fw_amps(int32_t amps_q);
#endif

#endif /* MAGLEV_FW_H */
