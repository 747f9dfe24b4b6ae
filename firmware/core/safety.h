/*
 * safety.h: the safety rules of maglevkit.rt.safety (docs/realtime.md, "The safety
 * specification"), rule for rule, in C. The limits are data (the same fields in the same
 * order as rt/safety.py's Limits, generated into maglev_rig.h); fs_check is one pure
 * function of (limits, state, raw reading, command, time since the last good sample).
 */
#ifndef MAGLEV_SAFETY_H
#define MAGLEV_SAFETY_H

#include <stdint.h>

/* Stop reasons: the codes of rt/safety.py's REASONS, and the firmware's own. */
enum fs_reason {
    FS_OK = 0,
    FS_COMPLETED = 1,
    FS_OVERRUN = 10,
    FS_BAD_READING = 11,
    FS_ADC_RAIL = 12,
    FS_OUT_OF_SPAN = 13,
    FS_OUT_OF_WINDOW = 14,
    FS_FROZEN = 15,
    FS_AT_SUPPORT = 16,
    FS_AT_FACE = 17,
    FS_BAD_COMMAND = 18,
    FS_CURRENT_BUDGET = 19,
    FS_WATCHDOG = 24,
    FS_HOST_TIMEOUT = 30, /* host-loop mode: no command frame within the stated periods */
    FS_HOST_STOP = 31     /* the host sent stop */
};

typedef struct {
    float sample_time;        /* s */
    float max_gap;            /* s: largest time allowed since the last good sample */
    uint8_t adc_clips;        /* 1: the first and last codes are rails */
    float adc_top;            /* the last code, 2**bits - 1 */
    float span_lo, span_hi;   /* codes the healthy rig can produce (inclusive) */
    float window_lo, window_hi; /* codes of the calibrated window */
    uint16_t frozen_samples;  /* repeats of one code allowed; 0: rule off */
    uint16_t stop_samples;    /* samples allowed at a stop while the command holds it there */
    float support_code, support_slope, support_width; /* codes, codes/A, codes */
    float support_current;    /* A: above it the magnet lifts off the support */
    float face_code, face_slope, face_width; /* codes, codes/A, codes */
    float face_current;       /* A: above it the magnet is held at the coil face */
    float peak_current;       /* A: commands are clamped to +-peak */
    float continuous_current; /* A */
    float budget;             /* A^2 s: the I^2t budget above the continuous rating */
} fs_limits;

typedef struct {
    float last_code;      /* the previous sample's code (NaN before the first) */
    uint16_t same_run;    /* consecutive samples that read last_code */
    uint16_t support_run; /* consecutive samples at the support with lifting current */
    uint16_t face_run;    /* consecutive samples at the face with holding current */
    float heat;           /* A^2 s spent above the continuous rating */
    float command;        /* A: the command written at the previous sample */
    /* Computed from the limits once, by fs_init, so a healthy sample skips float work:
     * codes in [calm_lo, calm_hi] pass the rail, span and window rules and are beyond
     * both stops' reach with any command the clamp lets through; a command within +-cool
     * with no heat spent passes the command rules as it is. */
    /* Kept as fs_order_key()s, so these tests are integer comparisons. */
    int32_t calm_lo, calm_hi; /* codes (calm_lo > calm_hi: none) */
    int32_t cool;             /* A (negative: none) */
} fs_state;

/* A float's bits as an int32 that orders as the float does: a > b for finite floats
 * when key(a) > key(b) (-0 keys below +0; a positive NaN above +inf, a negative one below
 * -inf), so a key test never passes a value the float test would fail. */
int32_t fs_order_key(float x);

/* A fresh state for a run under lim. */
void fs_init(const fs_limits *lim, fs_state *s);

/* One sample's rules. On a pass returns FS_OK, updates *s and sets *write to the command
 * clamped to the peak; on a trip returns the reason, leaves *s and sets *write to 0 A. */
uint8_t fs_check(const fs_limits *lim, fs_state *s, float code, float command, float elapsed,
                 float *write);

#endif /* MAGLEV_SAFETY_H */
