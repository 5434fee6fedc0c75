// What a board must supply to run the control task, checked at compile time.
//
// A Board is any type B with
//   P&       can_port()                 a CanPort (hal/can.hpp: send/receive/bus_state,
//                                       non-blocking), e.g. an FDCAN driver or an IsrCanPort
//   const C& clock() const              a Clock (hal/clock.hpp): uint64_t now_us() const,
//                                       monotonic microseconds
//   uint32_t tick_period_us() const     period of the control tick, > 0
//   uint32_t take_ticks()               tick periods elapsed since the last call, set by a
//                                       timer interrupt (SysTick, a TIM update): 0 = not yet,
//                                       1 = on time, n > 1 = n - 1 periods were missed.
//                                       Never blocks; the caller sleeps (WFI) if it wants to.
//
//   static_assert(ftsmc::hal::is_board_v<MyBoard>, "MyBoard does not meet hal/board.hpp");
//
// The parts are separate traits so that a failing static_assert names the
// missing one (board_has_can_port_v, board_has_clock_v, board_has_tick_v).
// Everything else a board does (clock tree, pins, NVIC priorities, calling
// the CAN driver's interrupt handler) stays in the board: the firmware never
// touches it.
#pragma once

#include <cstdint>
#include <type_traits>
#include <utility>

#include "ftsmc/hal/can.hpp"
#include "ftsmc/hal/clock.hpp"

namespace ftsmc::hal {

namespace board_detail {
template <class R>
constexpr bool is_port_ref = std::is_lvalue_reference_v<R> && is_can_port_v<std::remove_reference_t<R>>;
template <class R>
constexpr bool is_clock_ref =
    std::is_lvalue_reference_v<R> && is_clock_v<std::remove_cv_t<std::remove_reference_t<R>>>;
}  // namespace board_detail

template <class B, class = void>
struct board_has_can_port : std::false_type {};
template <class B>
struct board_has_can_port<B, std::void_t<decltype(std::declval<B&>().can_port())>>
    : std::bool_constant<board_detail::is_port_ref<decltype(std::declval<B&>().can_port())>> {};
template <class B>
inline constexpr bool board_has_can_port_v = board_has_can_port<B>::value;

template <class B, class = void>
struct board_has_clock : std::false_type {};
template <class B>
struct board_has_clock<B, std::void_t<decltype(std::declval<const B&>().clock())>>
    : std::bool_constant<board_detail::is_clock_ref<decltype(std::declval<const B&>().clock())>> {};
template <class B>
inline constexpr bool board_has_clock_v = board_has_clock<B>::value;

template <class B, class = void>
struct board_has_tick : std::false_type {};
template <class B>
struct board_has_tick<B, std::void_t<decltype(std::declval<const B&>().tick_period_us()),
                                     decltype(std::declval<B&>().take_ticks())>>
    : std::bool_constant<std::is_same_v<decltype(std::declval<const B&>().tick_period_us()), uint32_t> &&
                         std::is_same_v<decltype(std::declval<B&>().take_ticks()), uint32_t>> {};
template <class B>
inline constexpr bool board_has_tick_v = board_has_tick<B>::value;

template <class B>
inline constexpr bool is_board_v = board_has_can_port_v<B> && board_has_clock_v<B> && board_has_tick_v<B>;
template <class B>
struct is_board : std::bool_constant<is_board_v<B>> {};

// The port and clock types of a board (for templates such as ControlTask).
template <class B>
using board_port_t = std::remove_reference_t<decltype(std::declval<B&>().can_port())>;
template <class B>
using board_clock_t = std::remove_cv_t<std::remove_reference_t<decltype(std::declval<const B&>().clock())>>;

}  // namespace ftsmc::hal
