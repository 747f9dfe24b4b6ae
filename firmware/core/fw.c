/* fw.c: the firmware core of fw.h. */
#include "fw.h"

#include <string.h>

#include "maglev_rig.h"
#ifdef MC_FIXED
#include <math.h>

#include "maglev_fixed.h"
#endif

const fs_limits fw_limits = MR_LIMITS;
static const fs_band SUPPORT_BANDS[] FS_ROM = MR_SUPPORT_BANDS;
static const fs_band FACE_BANDS[] FS_ROM = MR_FACE_BANDS;
const fs_stops fw_stops = {{MR_SUPPORT_FIRST, MR_SUPPORT_CODES, SUPPORT_BANDS},
                           {MR_FACE_FIRST, MR_FACE_CODES, FACE_BANDS}};

void fw_init(fw_state *fw, uint8_t last_reset)
{
    memset(fw, 0, sizeof *fw);
    mp_rx_init(&fw->rx);
    fs_init(&fw_limits, &fw->safety);
    fw->last_reset = last_reset;
    fw->stop_reason = last_reset == FW_WATCHDOG_RESET ? FS_WATCHDOG : FS_OK;
}

/* The position of each code that passes the span and window rules, computed by the host
 * as the simulator does (maglevkit.firmware.header.position_table); in flash on the AVR. */
static const float POSITIONS[MR_POSITION_CODES] FS_ROM = MR_POSITION_TABLE;

/* The table entry of an A/D code. A code outside the table trips the span or window rule
 * at this sample, so the position it reads (the table's end) never reaches the coil. */
static uint16_t table_entry(uint16_t adc_code)
{
    const uint16_t last = (uint16_t)(MR_POSITION_FIRST + MR_POSITION_CODES - 1u);
    const uint16_t c = adc_code < MR_POSITION_FIRST ? (uint16_t)MR_POSITION_FIRST
                                                    : (adc_code > last ? last : adc_code);
    return (uint16_t)(c - MR_POSITION_FIRST);
}

float fw_position(uint16_t adc_code)
{
    return FS_ROM_FLOAT(&POSITIONS[table_entry(adc_code)]);
}

#ifdef MC_FIXED
#if MF_FRAC_Y != MC_FRAC_Y || MF_FRAC_U != MC_FRAC_U
#error "maglev_fixed.h was generated for another export's formats"
#endif

/* The same positions in counts of 2^-MC_FRAC_Y m (maglevkit.firmware.fixed_header). */
static const int32_t POSITIONS_Q[MR_POSITION_CODES] FS_ROM = MF_POSITION_TABLE_Q;

int32_t fw_position_q(uint16_t adc_code)
{
    return FS_ROM_I32(&POSITIONS_Q[table_entry(adc_code)]);
}

uint16_t fw_dac_code_q(int32_t amps_q)
{
    /* 2^16 times amps * gain + offset (a byte shift), its floor, clamped to the codes */
    uint32_t acc = MF_DAC_BIAS;
    MC_MAC_ADD(acc, (uint32_t)amps_q << MF_DAC_UPSHIFT, MF_DAC_K); /* a limited command */
    if ((int32_t)acc < 0) {
        return 0u;
    }
    const uint32_t code = acc >> 16;
    return code >= MR_DAC_LEVELS - 1u ? (uint16_t)(MR_DAC_LEVELS - 1u) : (uint16_t)code;
}

float fw_amps(int32_t amps_q)
{
    /* (float)amps_q times 2^-MC_FRAC_U by its exponent field: a nonzero count converts to
     * a float of exponent >= 0, which stays normal (ldexpf takes twice as long) */
    const float f = (float)amps_q;
    uint32_t bits;
    memcpy(&bits, &f, sizeof bits);
    if (amps_q != 0) {
        bits -= (uint32_t)MC_FRAC_U << 23;
    }
    float out;
    memcpy(&out, &bits, sizeof out);
    return out;
}

/* A position, m, in counts of 2^-MC_FRAC_Y m, to nearest, clamped to the export's input
 * range as mc_update clamps the simulator's (NaN to its low end). */
static int32_t position_q(float m)
{
    const float q = floorf(ldexpf(m, MC_FRAC_Y) + 0.5f);
    if (!(q >= (float)MC_Y_MIN_Q)) {
        return MC_Y_MIN_Q;
    }
    const int32_t v = q > (float)MC_Y_MAX_Q ? MC_Y_MAX_Q : (int32_t)q;
    return v > MC_Y_MAX_Q ? MC_Y_MAX_Q : (v < MC_Y_MIN_Q ? MC_Y_MIN_Q : v);
}
#endif

uint16_t fw_dac_code(float amps)
{
    /* Clamped in float before the conversion, which then truncates a non-negative value:
     * the floor of the nearest-code rounding. */
    const float steps = amps * MR_DAC_CODES_PER_A + MR_DAC_OFFSET;
    const float top = (float)(MR_DAC_LEVELS - 1u);
    return steps < 0.0f ? 0u : (steps >= top ? (uint16_t)(MR_DAC_LEVELS - 1u) : (uint16_t)steps);
}

/* Queue the tick's record, written in its slot: when the queue is full the newest record
 * is dropped, and the host sees the sample missing from the telemetry, except that a
 * record with a stop reason takes the newest one's place: the host always learns why the
 * run ended. */
static void put_record(fw_state *fw, uint8_t type, uint16_t adc_code, float command,
                       uint16_t dac_code, uint8_t flags, uint8_t stop_reason)
{
    uint8_t slot;
    if (fw->record_count < FW_RECORDS) {
        slot = (uint8_t)((fw->record_head + fw->record_count++) % FW_RECORDS);
    } else if (stop_reason != FS_OK) {
        slot = (uint8_t)((fw->record_head + FW_RECORDS - 1u) % FW_RECORDS);
    } else {
        return;
    }
    fw_record *rec = &fw->records[slot];
    rec->type = type;
    rec->sample = fw->k;
    rec->adc_code = adc_code;
    rec->command = command;
    rec->dac_code = dac_code;
    rec->flags = flags;
    rec->stop_reason = stop_reason;
}

/* a == b for the rules' write and the command: the same bits (the write is the command
 * itself, a clamped value or 0 A), a 4-byte comparison instead of a float one. */
static uint8_t same_float(float a, float b)
{
    uint32_t x, y;
    memcpy(&x, &a, sizeof x);
    memcpy(&y, &b, sizeof y);
    return x == y;
}

static void stop(fw_state *fw, uint8_t reason)
{
    fw->running = 0;
    fw->stop_reason = reason;
}

#if MR_COMPENSATION
/* The code the calibration reads: the A/D code less the coil's feedthrough at the command
 * written at the previous sample, round(MR_COMP_CODES_PER_A * i) codes (the simulator's
 * calibration of v - comp u; maglevkit.firmware.header.compensation). The position table
 * covers every shift a clamped command makes; below code 0 it reads the table's start. */
static uint16_t compensated_code(uint16_t adc_code, float command)
{
    const float x = MR_COMP_CODES_PER_A * command;
    const int32_t c = (int32_t)adc_code - (int32_t)(x < 0.0f ? x - 0.5f : x + 0.5f);
    return c < 0 ? 0u : (uint16_t)c;
}
#else
#define compensated_code(adc_code, command) (adc_code)
#endif

static void take_setpoint(fw_state *fw)
{
    fw->setpoint = fw->next_setpoint;
#ifdef MC_FIXED
    fw->setpoint_q = fw->next_setpoint_q;
#endif
    fw->next_from = 0;
}

/* The controller's command, A; with a fixed-point export also in its counts, *amps_q. */
static float onboard_command(fw_state *fw, uint16_t adc_code, uint8_t *flags, int32_t *amps_q)
{
    const uint16_t code = compensated_code(adc_code, fw->safety.command);
#ifdef MC_FIXED
    const int32_t y = fw_position_q(code);
    if (fw->k == 0u) {
        mc_reset_q(&fw->ctrl, y);
    }
#else
    const float y = fw_position(code);
    if (fw->k == 0u) {
        mc_reset(&fw->ctrl, (mc_real)y);
    }
#endif
    if (fw->next_from != 0u && fw->k >= fw->next_from) {
        take_setpoint(fw);
    }
    *amps_q = 0;
    if (fw->k < fw->control_start) {
        return 0.0f;
    }
    *flags |= FW_FLAG_CONTROL;
#ifdef MC_FIXED
    *amps_q = mc_update_q(&fw->ctrl, y, fw->setpoint_q);
    return fw_amps(*amps_q);
#else
    return (float)mc_update(&fw->ctrl, (mc_real)y, (mc_real)fw->setpoint);
#endif
}

static float host_command(fw_state *fw, uint8_t *flags)
{
    if (fw->host_fresh) {
        fw->host_fresh = 0;
        fw->host_missing = 0;
    } else if (fw->k > 0u) {
        fw->host_missing++;
        *flags |= FW_FLAG_HELD;
    }
    return fw->k > 0u ? fw->host_command : 0.0f;
}

uint16_t fw_tick(fw_state *fw, uint16_t adc_code, uint8_t late_periods)
{
    if (!fw->running) {
        return fw_dac_code(0.0f);
    }
    if (fw->n_samples != 0u && fw->k >= fw->n_samples) {
        stop(fw, FS_COMPLETED);
        const uint16_t dac = fw_dac_code(0.0f);
        put_record(fw, MP_TELEMETRY, adc_code, 0.0f, dac, 0u, FS_COMPLETED);
        return dac;
    }
    uint8_t flags = FW_FLAG_RUNNING;
    if (late_periods) {
        flags |= FW_FLAG_OVERRUN;
        fw->overruns++;
    }
    int32_t amps_q = 0;
    const uint8_t onboard = fw->mode == FW_ONBOARD;
    const float command = onboard ? onboard_command(fw, adc_code, &flags, &amps_q)
                                  : host_command(fw, &flags);
    float write = 0.0f;
    const float elapsed =
        late_periods ? (float)(1u + late_periods) * MR_SAMPLE_TIME : MR_SAMPLE_TIME;
    uint8_t reason =
        fs_check(&fw_limits, &fw_stops, &fw->safety, adc_code, command, elapsed, &write);
    if (reason == FS_OK && fw->mode == FW_HOST && fw->host_missing > MR_HOST_TIMEOUT_PERIODS) {
        reason = FS_HOST_TIMEOUT;
        write = 0.0f;
    }
    const uint8_t as_computed = same_float(write, command);
    if (!as_computed && reason == FS_OK) {
        flags |= FW_FLAG_CLAMPED;
    }
#ifdef MC_FIXED
    /* the controller's command as it is, in integers; a clamped or stopped one in float */
    const uint16_t dac = onboard && as_computed ? fw_dac_code_q(amps_q) : fw_dac_code(write);
#else
    const uint16_t dac = fw_dac_code(write);
    (void)onboard;
    (void)amps_q;
#endif
    put_record(fw, fw->mode == FW_HOST && reason == FS_OK ? MP_READING : MP_TELEMETRY,
               adc_code, write, dac, flags, reason);
    fw->k++;
    if (reason != FS_OK) {
        stop(fw, reason);
    }
    return dac;
}

void fw_note_cycles(fw_state *fw, uint16_t cycles)
{
    if (cycles > fw->cycles_max) {
        fw->cycles_max = cycles;
    }
}

static uint8_t ack(fw_state *fw, uint8_t ok)
{
    fw->ack_status = ok ? 0u : 1u;
    return MP_ACK;
}

uint8_t fw_handle(fw_state *fw, const mp_msg *msg)
{
    const uint8_t *b = msg->body;
    switch (msg->type) {
    case MP_HELLO:
        return MP_HELLO_REPLY;
    case MP_STATS_REQUEST:
        return MP_STATS;
    case MP_CONFIGURE:
        if (fw->running || b[0] > FW_HOST) {
            return ack(fw, 0);
        }
        fw->mode = b[0];
        fw->control_start = mp_get_u32(b + 1);
        fw->n_samples = mp_get_u32(b + 5);
        fw->setpoint = mp_get_f32(b + 9);
#ifdef MC_FIXED
        fw->setpoint_q = position_q(fw->setpoint);
#endif
        fw->next_from = 0;
        fw->configured = 1;
        return ack(fw, 1);
    case MP_SETPOINT:
        fw->next_from = mp_get_u32(b);
        fw->next_setpoint = mp_get_f32(b + 4);
#ifdef MC_FIXED
        fw->next_setpoint_q = position_q(fw->next_setpoint);
#endif
        if (fw->next_from <= fw->k) {
            take_setpoint(fw);
        }
        return ack(fw, 1);
    case MP_START:
        if (!fw->configured || fw->running) {
            return ack(fw, 0);
        }
        fs_init(&fw_limits, &fw->safety);
        fw->k = 0;
        fw->host_fresh = 0;
        fw->host_missing = 0;
        fw->host_command = 0.0f;
        fw->stop_reason = FS_OK;
        fw->running = 1;
        return ack(fw, 1);
    case MP_STOP:
        if (fw->running) {
            stop(fw, FS_HOST_STOP);
        }
        return ack(fw, 1);
    case MP_COMMAND:
        if (fw->running && fw->mode == FW_HOST && mp_get_u32(b) + 1u == fw->k) {
            fw->host_command = mp_get_f32(b + 4);
            fw->host_fresh = 1;
        }
        return 0;
    default:
        return 0; /* board-to-host types are not for us */
    }
}

uint8_t fw_reply(fw_state *fw, uint8_t type, const mp_msg *msg, uint8_t *out)
{
    uint8_t body[MP_MAX_BODY];
    uint8_t len = 0;
    switch (type) {
    case MP_HELLO_REPLY:
        memset(body, 0, 12);
        /* the name, NUL-padded to 12 bytes (not terminated when it fills them) */
        memcpy(body, MC_NAME, sizeof MC_NAME - 1u < 12u ? sizeof MC_NAME - 1u : 12u);
        mp_put_u16(body + 12, (uint16_t)(MR_SAMPLE_TIME * 1e6f + 0.5f));
        body[14] = MR_ADC_BITS;
        body[15] = MR_DAC_BITS;
        body[16] = MR_HOST_TIMEOUT_PERIODS;
        body[17] = FW_BOARD;
        body[18] = fw->last_reset;
        len = MP_HELLO_REPLY_SIZE;
        break;
    case MP_STATS: {
        const mp_counts *c = &fw->rx.counts;
        const uint32_t v[9] = {c->bad_cobs, c->bad_length, c->bad_crc, c->bad_version,
                               c->bad_type, c->duplicate, c->out_of_order, fw->overruns,
                               fw->cycles_max};
        for (uint8_t i = 0; i < 9u; i++) {
            mp_put_u16(body + 2u * i, (uint16_t)(v[i] > 0xFFFFu ? 0xFFFFu : v[i]));
        }
        len = MP_STATS_SIZE;
        break;
    }
    case MP_ACK:
        body[0] = msg->type;
        body[1] = fw->ack_status;
        mp_put_u16(body + 2, msg->seq);
        len = MP_ACK_SIZE;
        break;
    default:
        return 0;
    }
    return mp_encode(type, fw->tx_seq++, body, len, out);
}

uint8_t fw_take_record(fw_state *fw, fw_record *out)
{
    if (fw->record_count == 0u) {
        return 0;
    }
    *out = fw->records[fw->record_head];
    fw->record_head = (uint8_t)((fw->record_head + 1u) % FW_RECORDS);
    fw->record_count--;
    return 1;
}

uint8_t fw_record_frame(fw_state *fw, const fw_record *rec, uint8_t *out)
{
    uint8_t body[MP_TELEMETRY_SIZE];
    mp_put_u32(body, rec->sample);
    mp_put_u16(body + 4, rec->adc_code);
    if (rec->type == MP_READING) {
        return mp_encode(MP_READING, fw->tx_seq++, body, MP_READING_SIZE, out);
    }
    mp_put_f32(body + 6, rec->command);
    mp_put_u16(body + 10, rec->dac_code);
    body[12] = rec->flags;
    body[13] = rec->stop_reason;
    return mp_encode(MP_TELEMETRY, fw->tx_seq++, body, MP_TELEMETRY_SIZE, out);
}
