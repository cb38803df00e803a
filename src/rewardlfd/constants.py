"""Constants of the project in one home: the paper's reference values and derived numbers.

A value the paper reports is compared against here, never returned as a result. A number that
is derived from others (a total mass, a bound) is computed from them, not typed in again.
"""

from __future__ import annotations

__all__: list[str] = []
