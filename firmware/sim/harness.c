/*
 * harness.c: maglev-sim, the ATmega328P firmware in simavr, in lockstep with a host that
 * runs the plant (maglevkit.firmware.pil). Cycle-accurate; emulated time stops while the
 * host computes the next reading, so a run is deterministic.
 *
 *   maglev-sim FIRMWARE.elf [AREF_MV]
 *
 * The chip (atmega328p) and its clock (16 MHz) are set here, not by an AVR_MCU section in
 * the ELF (simavr 1.6 misloads initialised data when the ELF names the chip), and the
 * emulator never sleeps in real time. The board's pins (firmware/avr/board.c): PD5 the
 * timing pin, PB1 (OC1A) the SPI A/D's chip select, PB0 the SPI D/A's, PB2 (OC1B) the
 * D/A's LDAC (its output follows its input register on LDAC's falling edge, or at the
 * chip select's rising edge while LDAC is low); USART0 is bridged to the host. The
 * timer-driven pins are watched as Timer1's compare outputs; LDAC as a port pin too while
 * the firmware drives it itself (COM1B off: after a stop, or all along in the board's
 * no-delay mode, where LDAC stays low from reset and the output follows each load).
 *
 * The on-chip A/D (a 10-bit rig, MAGLEV_ADC_INTERNAL): the board's Timer1 overflow starts
 * its conversion (auto trigger), which simavr 1.6 does not model ("unimplemented auto
 * trigger mode"), so the harness raises the A/D's trigger itself at the period's start,
 * OC1A's falling edge, the sampling instant of either A/D, with the code's millivolts on
 * ADC0. simavr converts millivolts to floor(mv 1023 / vref) (not the silicon's 1024
 * steps), so the harness feeds ceil(code vref / 1023) mV, whose conversion is the code the
 * host's A/D model gave (exact for a reference of at least 1023 mV). AREF_MV is the
 * voltage on AREF (default 5000; a 10-bit rig's adc.v_max); AVcc is the Uno's 5 V.
 *
 * SPI timing: simavr 1.6 clocks every master SPI byte out in a fixed 100 us, whatever the
 * clock divider (fixed upstream after 1.6). The harness times each byte itself from
 * SPCR/SPSR, as the silicon does (8 SPI clocks of f_cpu / divider), and answers it then;
 * the library's own late completion only sets SPIF again while the bus is idle.
 *
 * The timing model: the host samples its plant at each 'A' record's cycle (the period's
 * start) and applies each 'D' record's code from that record's cycle on: the next
 * period's start with the board's one-sample latch; in its no-delay mode, the cycle the
 * tick loads the D/A (its chip select rises), near the tick's end.
 *
 * Binary records on stdin / stdout, little-endian:
 *   to the host    'A' u64 cycle             the A/D samples (its CS falls): the host
 *                                            answers 'a' u16 code before the run goes on
 *                  'D' u64 cycle u16 code    the D/A's output takes a code
 *                  'P' u64 cycle u8 level    the timing pin changes
 *                  'U' u64 cycle u8 byte     the board sent a UART byte
 *                  'E' u64 cycle u8 state    the run reached its target cycle (or the
 *                                            core stopped: state is simavr's cpu state)
 *   from the host  'r' u64 cycle             run until this cycle
 *                  'u' u8 n, n bytes         bytes for the board's UART input
 *                  'q'                       quit
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "avr_adc.h"
#include "avr_ioport.h"
#include "avr_spi.h"
#include "avr_timer.h"
#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_elf.h"

#define MCU "atmega328p"
#define F_CPU_HZ 16000000u
#define PIN_TIMING 5 /* on port D */
#define PIN_DAC_CS 0 /* on port B */
#define PIN_ADC_CS 1
#define PIN_LDAC 2
#define QUEUE_SIZE 4096u
#define SPCR_ADDR 0x4Cu /* data-space addresses of the ATmega328P's SPI registers */
#define SPSR_ADDR 0x4Du
#define SPDR_ADDR 0x4Eu
#define TCCR1A_ADDR 0x80u
#define COM1B_MASK 0x30u
#define ADMUX_ADDR 0x7Cu
#define AVCC_MV 5000u
#define ADC_TOP 1023u /* simavr's full-scale code */

static avr_t *avr;
static avr_irq_t *spi_in;
static avr_irq_t *uart_in;
static avr_irq_t *adc_irq; /* the on-chip A/D's inputs */
static uint32_t aref_mv = AVCC_MV;
static uint8_t adc_selected, dac_selected;
static uint16_t adc_code;   /* the code the SPI A/D shifts out */
static uint8_t spi_count;   /* bytes clocked since the chip select fell */
static uint16_t dac_word;
static uint16_t dac_input; /* the D/A's input register */
static uint8_t ldac_low = 1; /* the pin is low from reset */
static uint8_t queue[QUEUE_SIZE];
static uint32_t q_head, q_tail;
static uint8_t xon = 1;
static FILE *records; /* the record stream: stdout, kept apart from simavr's own log */

static void put(const void *p, size_t n)
{
    if (fwrite(p, 1, n, records) != n) {
        exit(3);
    }
}

static void get(void *p, size_t n)
{
    if (fread(p, 1, n, stdin) != n) {
        exit(0); /* the host went away */
    }
}

static void event(char kind, const void *payload, size_t n)
{
    const uint64_t cycle = avr->cycle;
    put(&kind, 1);
    put(&cycle, sizeof cycle);
    put(payload, n);
}

static void flush_uart(void)
{
    while (xon && q_tail != q_head) {
        avr_raise_irq(uart_in, queue[q_tail]);
        q_tail = (q_tail + 1u) % QUEUE_SIZE;
    }
}

static void on_adc_cs(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    if (!value && !adc_selected) { /* falling edge: the conversion's sampling instant */
        event('A', NULL, 0);
        fflush(records);
        char kind;
        get(&kind, 1);
        if (kind != 'a') {
            exit(4);
        }
        get(&adc_code, sizeof adc_code);
        spi_count = 0;
        const uint8_t refs = avr->data[ADMUX_ADDR] >> 6; /* REFS: 0 AREF, 1 AVcc, 3 1.1 V */
        const uint32_t vref = refs == 0u ? aref_mv : (refs == 3u ? 1100u : AVCC_MV);
        avr_raise_irq(adc_irq + ADC_IRQ_ADC0, (adc_code * vref + ADC_TOP - 1u) / ADC_TOP);
        avr_raise_irq(adc_irq + ADC_IRQ_IN_TRIGGER, 1); /* no effect unless auto-triggered */
    }
    adc_selected = !value;
}

static void on_dac_cs(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    if (!value && !dac_selected) {
        spi_count = 0;
        dac_word = 0;
    } else if (value && dac_selected) { /* rising edge: the word enters the input register */
        dac_input = dac_word & 0x0FFFu;
        if (ldac_low) {
            event('D', &dac_input, sizeof dac_input);
        }
    }
    dac_selected = !value;
}

static void on_ldac(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    if (param && (avr->data[TCCR1A_ADDR] & COM1B_MASK)) {
        return; /* the port pin, while the timer drives it */
    }
    if (!value && !ldac_low) {
        event('D', &dac_input, sizeof dac_input);
    }
    ldac_low = !value;
}

static void on_timing(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    const uint8_t level = (uint8_t)value;
    event('P', &level, 1);
}

/* A byte the board clocked out: answer with the A/D's next byte (MCP3201: two clocks of
 * sampling, a null bit, then B11..B0, then B1 again), or collect the D/A's word. */
static void spi_byte(uint8_t value)
{
    if (adc_selected) {
        const uint16_t word = (uint16_t)(adc_code << 1); /* 000 B11..B0 x in 16 clocks */
        const uint8_t reply = spi_count == 0 ? (uint8_t)(word >> 8) : (uint8_t)word;
        spi_count++;
        avr_raise_irq(spi_in, reply);
    } else if (dac_selected) {
        dac_word = (uint16_t)((dac_word << 8) | value);
        spi_count++;
        avr_raise_irq(spi_in, 0);
    } else {
        avr_raise_irq(spi_in, 0);
    }
}

static uint8_t spi_sent;

static avr_cycle_count_t spi_done(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)a;
    (void)when;
    (void)param;
    spi_byte(spi_sent);
    return 0;
}

static void on_spdr_write(avr_t *a, avr_io_addr_t addr, uint8_t v, void *param)
{
    static const uint8_t divider[4] = {4, 16, 64, 128};
    (void)addr;
    (void)param;
    uint16_t div = divider[a->data[SPCR_ADDR] & 0x3u];
    if (a->data[SPSR_ADDR] & 0x1u) { /* SPI2X */
        div >>= 1;
    }
    spi_sent = v;
    avr_cycle_timer_register(a, (avr_cycle_count_t)div * 8u, spi_done, NULL);
}

static void on_uart_out(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    const uint8_t b = (uint8_t)value;
    event('U', &b, 1);
}

static void on_xon(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)value;
    (void)param;
    xon = 1;
    flush_uart();
}

static void on_xoff(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)value;
    (void)param;
    xon = 0;
}

static void no_sleep(avr_t *a, avr_cycle_count_t how_long)
{
    (void)a;
    (void)how_long;
}

static void watch(char port, int pin, avr_irq_notify_t fn)
{
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(port), pin), fn, NULL);
}

int main(int argc, char **argv)
{
    if (argc != 2 && argc != 3) {
        fprintf(stderr, "usage: maglev-sim FIRMWARE.elf [AREF_MV]\n");
        return 2;
    }
    if (argc == 3) {
        aref_mv = (uint32_t)strtoul(argv[2], NULL, 10);
        if (aref_mv < ADC_TOP || aref_mv > AVCC_MV) {
            fprintf(stderr, "maglev-sim: AREF_MV must be from 1023 to 5000\n");
            return 2;
        }
    }
    records = fdopen(dup(STDOUT_FILENO), "wb");
    if (!records || dup2(STDERR_FILENO, STDOUT_FILENO) < 0) { /* simavr prints to stdout */
        return 3;
    }
    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(argv[1], &fw) != 0) {
        fprintf(stderr, "maglev-sim: cannot read %s\n", argv[1]);
        return 2;
    }
    strcpy(fw.mmcu, MCU);
    fw.frequency = F_CPU_HZ;
    avr = avr_make_mcu_by_name(fw.mmcu);
    if (!avr) {
        return 2;
    }
    avr->log = 0; /* quiet: no "Loaded ..." lines */
    avr_init(avr);
    avr->log = 0;
    avr_load_firmware(avr, &fw);
    avr->frequency = F_CPU_HZ;
    avr->sleep = no_sleep;
    avr->vcc = avr->avcc = AVCC_MV;
    avr->aref = aref_mv;

    uint32_t flags = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~(uint32_t)AVR_UART_FLAG_STDIO;
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                            on_uart_out, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON),
                            on_xon, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF),
                            on_xoff, NULL);
    spi_in = avr_io_getirq(avr, AVR_IOCTL_SPI_GETIRQ(0), SPI_IRQ_INPUT);
    avr_register_io_write(avr, SPDR_ADDR, on_spdr_write, NULL);
    adc_irq = avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0);
    adc_selected = dac_selected = 0;
    watch('B', PIN_DAC_CS, on_dac_cs);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), PIN_LDAC), on_ldac,
                            (void *)1);
    watch('D', PIN_TIMING, on_timing);
    avr_irq_t *comp = avr_io_getirq(avr, AVR_IOCTL_TIMER_GETIRQ('1'), TIMER_IRQ_OUT_COMP);
    avr_irq_register_notify(comp + 0, on_adc_cs, NULL);
    avr_irq_register_notify(comp + 1, on_ldac, NULL);

    for (;;) {
        fflush(records);
        char kind;
        get(&kind, 1);
        if (kind == 'q') {
            return 0;
        }
        if (kind == 'u') {
            uint8_t n, bytes[255];
            get(&n, 1);
            get(bytes, n);
            for (uint8_t i = 0; i < n; i++) {
                if ((q_head + 1u) % QUEUE_SIZE != q_tail) {
                    queue[q_head] = bytes[i];
                    q_head = (q_head + 1u) % QUEUE_SIZE;
                }
            }
            flush_uart();
            continue;
        }
        if (kind != 'r') {
            return 4;
        }
        uint64_t until;
        get(&until, sizeof until);
        int state = cpu_Running;
        while (avr->cycle < until && (state == cpu_Running || state == cpu_Sleeping)) {
            state = avr_run(avr);
            if (q_tail != q_head) {
                flush_uart();
            }
        }
        const uint8_t st = (uint8_t)state;
        event('E', &st, 1);
    }
}
