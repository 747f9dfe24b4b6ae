/*
 * board.c: the STM32F4 board layer (STM32F405 / F407, Cortex-M4F with its FPU), on the
 * 16 MHz internal oscillator (no PLL: the FPU leaves ample headroom at 16 MHz, and every
 * peripheral clock below is then exact).
 *
 *   TIM2 makes the sample grid in hardware, MR_PERIOD_CYCLES cycles a period (maglev_rig.h,
 *   from the rig file's sample_time): its update event (TRGO) starts the on-chip 12-bit
 *   ADC1 on PA0. The ADC's end-of-conversion interrupt runs the tick: fw_tick, then the
 *   on-chip 12-bit DAC's holding register (PA4). The output mode is the rig file's
 *   delay_samples (MR_DELAY_SAMPLES), as on the ATmega328P board: 1, the same TRGO moves
 *   the holding register to the output, so the command computed one period earlier
 *   reaches the amplifier at the same instant of every period (one sample of computation
 *   delay); 0, a software trigger moves it at once, the tick's time after the reading.
 *   A safety stop writes 0 A to the DAC at once (software trigger).
 *   USART2 (PA2 TX, PA3 RX) at 1 Mbaud is the host link: received bytes by interrupt into
 *   a ring, frames sent from the main loop. The independent watchdog (15 ms) is kicked by
 *   the main loop only when the tick has run since the last kick.
 *   The tick's length is read from SysTick, free-running at the CPU clock.
 *
 * MAGLEV_QEMU: for qemu-system-arm -M netduinoplus2 (STM32F405), which models the USARTs
 * but not the DAC, nor the ADC's input: USART1 carries the converters instead. Each
 * 2-byte little-endian A/D code the host sends there runs one tick, and the tick answers
 * with the 2-byte D/A code. QEMU is not cycle-accurate: this variant checks function (the
 * core, the link, the FPU's arithmetic), never timing.
 * Everything else is firmware/core.
 */
#include <stdint.h>

#include "fw.h"
#include "maglev_rig.h"

#if MR_ADC_BITS != 12 || MR_DAC_BITS != 12
#error "the STM32F4's A/D and D/A have 12 bits: give the rig file adc.bits = dac.bits = 12"
#endif

#define REG(addr) (*(volatile uint32_t *)(addr))

#define F_CPU_HZ 16000000u /* the internal oscillator, HSI */

/* RCC */
#define RCC_AHB1ENR REG(0x40023830u)
#define RCC_APB1ENR REG(0x40023840u)
#define RCC_APB2ENR REG(0x40023844u)
#define RCC_CSR REG(0x40023874u)
#define RCC_CSR_RMVF (1u << 24)
#define RCC_CSR_IWDGRSTF (1u << 29)
/* GPIOA */
#define GPIOA_MODER REG(0x40020000u)
#define GPIOA_AFRL REG(0x40020020u)
/* TIM2 */
#define TIM2_CR1 REG(0x40000000u)
#define TIM2_CR2 REG(0x40000004u)
#define TIM2_SR REG(0x40000010u)
#define TIM2_PSC REG(0x40000028u)
#define TIM2_ARR REG(0x4000002Cu)
#define TIM_SR_UIF 1u
#define TIM_CR2_MMS_UPDATE (2u << 4) /* TRGO on the update event */
/* ADC1 */
#define ADC1_SR REG(0x40012000u)
#define ADC1_CR1 REG(0x40012004u)
#define ADC1_CR2 REG(0x40012008u)
#define ADC1_SQR3 REG(0x40012034u)
#define ADC1_DR REG(0x4001204Cu)
#define ADC_CR1_EOCIE (1u << 5)
#define ADC_CR2_ADON 1u
#define ADC_CR2_EXTSEL_TIM2_TRGO (6u << 24)
#define ADC_CR2_EXTEN_RISING (1u << 28)
/* DAC */
#define DAC_CR REG(0x40007400u)
#define DAC_SWTRIGR REG(0x40007404u)
#define DAC_DHR12R1 REG(0x40007408u)
#define DAC_CR_EN1 1u
#define DAC_CR_TEN1 (1u << 2)
#define DAC_CR_TSEL1_TIM2_TRGO (4u << 3)
#define DAC_CR_TSEL1_SOFTWARE (7u << 3)
#if MR_DELAY_SAMPLES == 1
#define DAC_CR_RUN (DAC_CR_EN1 | DAC_CR_TEN1 | DAC_CR_TSEL1_TIM2_TRGO) /* out at the next TRGO */
#else
#define DAC_CR_RUN (DAC_CR_EN1 | DAC_CR_TEN1 | DAC_CR_TSEL1_SOFTWARE) /* out when triggered */
#endif
/* USART1, USART2 */
#define USART1_BASE 0x40011000u
#define USART2_BASE 0x40004400u
#define USART_SR(b) REG((b) + 0x00u)
#define USART_DR(b) REG((b) + 0x04u)
#define USART_BRR(b) REG((b) + 0x08u)
#define USART_CR1(b) REG((b) + 0x0Cu)
#define USART_SR_RXNE (1u << 5)
#define USART_SR_TXE (1u << 7)
#define USART_CR1_ON ((1u << 13) | (1u << 5) | (1u << 3) | (1u << 2)) /* UE RXNEIE TE RE */
#define USART_BRR_1MBAUD 0x10u /* 16 MHz / (16 * 1.0) */
/* IWDG */
#define IWDG_KR REG(0x40003000u)
#define IWDG_PR REG(0x40003004u)
#define IWDG_RLR REG(0x40003008u)
#define IWDG_KEY_KICK 0xAAAAu
#define IWDG_KEY_UNLOCK 0x5555u
#define IWDG_KEY_START 0xCCCCu
#define IWDG_RELOAD_15MS 120u /* 32 kHz LSI / 4 = 8 kHz: 120 counts, 15 ms */
/* the core's SysTick and NVIC */
#define SYST_CSR REG(0xE000E010u)
#define SYST_RVR REG(0xE000E014u)
#define SYST_CVR REG(0xE000E018u)
#define SYST_ON 5u /* enabled, on the CPU clock, no interrupt */
#define NVIC_ISER0 REG(0xE000E100u)
#define NVIC_ISER1 REG(0xE000E104u)
#define IRQ_ADC 18u
#define IRQ_USART1 37u
#define IRQ_USART2 38u

#define RX_SIZE 64u /* bytes; a power of two */

static fw_state fw;
static volatile uint8_t rx_buf[RX_SIZE];
static volatile uint8_t rx_head, rx_tail;
static volatile uint8_t ticked;
static uint8_t late_next;

static inline void irq_off(void) { __asm__ volatile("cpsid i" ::: "memory"); }
static inline void irq_on(void) { __asm__ volatile("cpsie i" ::: "memory"); }

static void put_byte(uint32_t usart, uint8_t b)
{
    while (!(USART_SR(usart) & USART_SR_TXE)) {
    }
    USART_DR(usart) = b;
}

static void send(const uint8_t *data, uint8_t n)
{
    for (uint8_t i = 0; i < n; i++) {
        put_byte(USART2_BASE, data[i]);
    }
}

/* One sample: the reading in, the D/A code out (returned; the caller writes it). */
static uint16_t tick(uint16_t code)
{
    ticked = 1;
    const uint32_t start = SYST_CVR;
    const uint16_t dac = fw_tick(&fw, code, late_next);
    fw_note_cycles(&fw, (uint16_t)((start - SYST_CVR) & 0x00FFFFFFu));
    return dac;
}

#ifdef MAGLEV_QEMU
static uint8_t conv_lo, conv_have;

void USART1_IRQHandler(void)
{
    const uint8_t b = (uint8_t)USART_DR(USART1_BASE);
    if (!conv_have) {
        conv_lo = b;
        conv_have = 1;
        return;
    }
    conv_have = 0;
    const uint16_t dac = tick((uint16_t)(conv_lo | ((uint16_t)b << 8)));
    put_byte(USART1_BASE, (uint8_t)dac);
    put_byte(USART1_BASE, (uint8_t)(dac >> 8));
}
#else
void ADC_IRQHandler(void)
{
    const uint16_t code = (uint16_t)ADC1_DR; /* reading DR clears EOC */
    TIM2_SR = ~TIM_SR_UIF;
    if (!fw.running) {
        ticked = 1;
        return; /* idle: the DAC holds the 0 A written at start-up or at the stop */
    }
    const uint16_t dac = tick(code);
    DAC_DHR12R1 = dac;
#if MR_DELAY_SAMPLES == 0
    DAC_SWTRIGR = 1u; /* the command out now */
#else
    if (!fw.running) { /* a stop: 0 A now, not at the next period */
        DAC_CR = DAC_CR_EN1 | DAC_CR_TEN1 | DAC_CR_TSEL1_SOFTWARE;
        DAC_SWTRIGR = 1u;
        DAC_CR = DAC_CR_RUN;
    }
#endif
    late_next = (TIM2_SR & TIM_SR_UIF) ? 1u : 0u; /* the next period began meanwhile */
}
#endif

void USART2_IRQHandler(void)
{
    const uint8_t b = (uint8_t)USART_DR(USART2_BASE);
    const uint8_t next = (uint8_t)((rx_head + 1u) & (RX_SIZE - 1u));
    if (next != rx_tail) {
        rx_buf[rx_head] = b;
        rx_head = next;
    }
}

static int uart_read(void)
{
    if (rx_tail == rx_head) {
        return -1;
    }
    const uint8_t b = rx_buf[rx_tail];
    rx_tail = (uint8_t)((rx_tail + 1u) & (RX_SIZE - 1u));
    return b;
}

static void setup(void)
{
    RCC_AHB1ENR |= 1u;                                /* GPIOA */
    RCC_APB1ENR |= (1u << 0) | (1u << 17) | (1u << 29); /* TIM2, USART2, DAC */
    RCC_APB2ENR |= (1u << 4) | (1u << 8);             /* USART1, ADC1 */
    /* PA0 and PA4 analog; PA2, PA3 alternate function 7 (USART2) */
    GPIOA_MODER = (GPIOA_MODER & ~0x3FFu) | (3u << 0) | (2u << 4) | (2u << 6) | (3u << 8);
    GPIOA_AFRL = (GPIOA_AFRL & ~0xFF00u) | (7u << 8) | (7u << 12);
    DAC_CR = DAC_CR_EN1 | DAC_CR_TEN1 | DAC_CR_TSEL1_SOFTWARE;
    DAC_DHR12R1 = fw_dac_code(0.0f);
    DAC_SWTRIGR = 1u; /* 0 A first */
    DAC_CR = DAC_CR_RUN;
    USART_BRR(USART2_BASE) = USART_BRR_1MBAUD;
    USART_CR1(USART2_BASE) = USART_CR1_ON;
    SYST_RVR = 0x00FFFFFFu;
    SYST_CVR = 0u;
    SYST_CSR = SYST_ON;
#ifdef MAGLEV_QEMU
    USART_BRR(USART1_BASE) = USART_BRR_1MBAUD;
    USART_CR1(USART1_BASE) = USART_CR1_ON;
    NVIC_ISER1 = (1u << (IRQ_USART1 - 32u)) | (1u << (IRQ_USART2 - 32u));
#else
    ADC1_SQR3 = 0u; /* channel 0: PA0 */
    ADC1_CR1 = ADC_CR1_EOCIE;
    ADC1_CR2 = ADC_CR2_ADON | ADC_CR2_EXTSEL_TIM2_TRGO | ADC_CR2_EXTEN_RISING;
    TIM2_PSC = 0u;
    TIM2_ARR = MR_PERIOD_CYCLES - 1u;
    TIM2_CR2 = TIM_CR2_MMS_UPDATE;
    TIM2_CR1 = 1u; /* count */
    NVIC_ISER0 = 1u << IRQ_ADC;
    NVIC_ISER1 = 1u << (IRQ_USART2 - 32u);
#endif
}

static uint8_t frame[MP_MAX_WIRE];

int main(void)
{
    const uint8_t reset = (RCC_CSR & RCC_CSR_IWDGRSTF) ? FW_WATCHDOG_RESET : FW_POWER_ON;
    RCC_CSR |= RCC_CSR_RMVF;
    fw_init(&fw, reset);
    setup();
    IWDG_KR = IWDG_KEY_UNLOCK;
    IWDG_PR = 0u; /* LSI / 4 */
    IWDG_RLR = IWDG_RELOAD_15MS;
    IWDG_KR = IWDG_KEY_START;
    irq_on();
    for (;;) {
#ifdef MAGLEV_QEMU
        IWDG_KR = IWDG_KEY_KICK; /* ticks come only with the host's codes (QEMU has no IWDG) */
#else
        if (ticked) { /* a stuck interrupt or a stuck loop both starve the watchdog */
            ticked = 0;
            IWDG_KR = IWDG_KEY_KICK;
        }
#endif
        for (int b = uart_read(); b >= 0; b = uart_read()) {
            mp_msg msg;
            if (mp_rx_byte(&fw.rx, (uint8_t)b, &msg)) {
                irq_off();
                const uint8_t reply = fw_handle(&fw, &msg);
                irq_on();
                send(frame, fw_reply(&fw, reply, &msg, frame));
            }
        }
        fw_record rec;
        irq_off();
        const uint8_t have = fw_take_record(&fw, &rec);
        irq_on();
        if (have) {
            send(frame, fw_record_frame(&fw, &rec, frame));
        }
    }
}
