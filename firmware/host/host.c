/*
 * host.c: the firmware core built for the host, as a shared library for the test suite:
 * the protocol receiver on a byte stream (fuzzed against the Python one), the safety check
 * (fed the same fault sequences as maglevkit.rt.safety.check), and the whole core (fw_tick,
 * fw_handle) driven without a board.
 */
#include <string.h>

#include "fw.h"
#include "maglev_rig.h"

/* Feed n bytes to a fresh receiver. Each accepted message is written to out as 32 bytes:
 * type, seq low, seq high, body length, body[28]. Returns the number of messages (at most
 * max); the counters go to *counts. */
uint32_t host_rx_stream(const uint8_t *data, uint32_t n, uint8_t *out, uint32_t max,
                        mp_counts *counts)
{
    mp_rx rx;
    mp_msg msg;
    uint32_t got = 0;
    mp_rx_init(&rx);
    for (uint32_t i = 0; i < n; i++) {
        if (mp_rx_byte(&rx, data[i], &msg) && got < max) {
            uint8_t *rec = out + 32u * got++;
            memset(rec, 0, 32);
            rec[0] = msg.type;
            rec[1] = (uint8_t)msg.seq;
            rec[2] = (uint8_t)(msg.seq >> 8);
            rec[3] = msg.len;
            memcpy(rec + 4, msg.body, msg.len);
        }
    }
    *counts = rx.counts;
    return got;
}

/* Encode one message; returns its wire length (out holds MP_MAX_WIRE bytes). */
uint8_t host_encode(uint8_t type, uint16_t seq, const uint8_t *body, uint8_t len, uint8_t *out)
{
    return mp_encode(type, seq, body, len, out);
}

/* Run fs_check over a sequence with the rig's limits; reasons[i] is sample i's reason and
 * writes[i] its write (A). Stops after the first trip; returns the samples checked. */
uint32_t host_safety(const uint16_t *codes, const float *commands, const float *elapsed,
                     uint32_t n, uint8_t *reasons, float *writes)
{
    fs_state s;
    fs_init(&fw_limits, &s);
    for (uint32_t i = 0; i < n; i++) {
        reasons[i] =
            fs_check(&fw_limits, &fw_stops, &s, codes[i], commands[i], elapsed[i], &writes[i]);
        if (reasons[i] != FS_OK) {
            return i + 1u;
        }
    }
    return n;
}

/* The whole core, without a board. */
static fw_state fw;

void host_init(uint8_t last_reset) { fw_init(&fw, last_reset); }

/* Feed received bytes; replies are appended to out (at most max bytes); returns their
 * length. */
uint32_t host_receive(const uint8_t *data, uint32_t n, uint8_t *out, uint32_t max)
{
    uint32_t used = 0;
    uint8_t frame[MP_MAX_WIRE];
    mp_msg msg;
    for (uint32_t i = 0; i < n; i++) {
        if (mp_rx_byte(&fw.rx, data[i], &msg)) {
            const uint8_t reply = fw_handle(&fw, &msg);
            const uint8_t len = fw_reply(&fw, reply, &msg, frame);
            if (used + len <= max) {
                memcpy(out + used, frame, len);
                used += len;
            }
        }
    }
    return used;
}

/* One tick; its telemetry frame (if any) goes to out[MP_MAX_WIRE], its length to *len.
 * Returns the D/A code. */
uint16_t host_tick(uint16_t adc_code, uint8_t late, uint8_t *out, uint8_t *len)
{
    const uint16_t dac = fw_tick(&fw, adc_code, late);
    fw_record rec;
    *len = fw_take_record(&fw, &rec) ? fw_record_frame(&fw, &rec, out) : 0u;
    return dac;
}

float host_position(uint16_t code) { return fw_position(code); }
uint16_t host_dac_code(float amps) { return fw_dac_code(amps); }
