"""A ring replay buffer holding every field of a transition in one float32 matrix.

One row per transition, columns
``[obs | action | next_obs | skill_input | next_skill_input | z | done]``;
a minibatch is then one `index_select` plus views, with no per-field Python work.
"""

from __future__ import annotations

import torch


class ReplayBuffer:
    """Fixed-capacity storage of transitions; sampling uses the caller's `torch.Generator`.

    Args:
        capacity: transitions kept; the oldest are overwritten.
        sizes: column widths, in the order of the fields.
    """

    FIELDS = ("obs", "action", "next_obs", "skill_input", "next_skill_input", "z", "done")

    def __init__(self, capacity: int, sizes: dict[str, int]) -> None:
        if list(sizes) != list(self.FIELDS):
            raise ValueError(f"sizes must name the fields {self.FIELDS} in order, got {list(sizes)}")
        self.capacity = int(capacity)
        self.sizes = dict(sizes)
        self.storage = torch.zeros((self.capacity, sum(sizes.values())))
        self.pointer = 0
        self.size = 0

    def add(self, rows: torch.Tensor) -> None:
        """Append ``(n, width)`` rows (the fields concatenated in order)."""
        n = rows.shape[0]
        if rows.shape[1] != self.storage.shape[1]:
            raise ValueError(f"rows have width {rows.shape[1]}, expected {self.storage.shape[1]}")
        if n >= self.capacity:
            rows, n = rows[-self.capacity:], self.capacity
        end = self.pointer + n
        if end <= self.capacity:
            self.storage[self.pointer:end] = rows
        else:
            first = self.capacity - self.pointer
            self.storage[self.pointer:] = rows[:first]
            self.storage[: n - first] = rows[first:]
        self.pointer = end % self.capacity
        self.size = min(self.size + n, self.capacity)

    def sample(self, batch_size: int, generator: torch.Generator) -> tuple[torch.Tensor, ...]:
        """A minibatch drawn uniformly with replacement, as one view per field."""
        index = torch.randint(0, self.size, (batch_size,), generator=generator)
        return self.storage.index_select(0, index).split(list(self.sizes.values()), dim=1)

    def state_dict(self) -> dict:
        return {"storage": self.storage[: self.size].clone(), "pointer": self.pointer,
                "size": self.size, "capacity": self.capacity}

    def load_state_dict(self, state: dict) -> None:
        storage = state["storage"]
        if storage.shape[1] == self.storage.shape[1] - self.sizes["done"]:
            # Written before the done column existed, when no transition ended an episode.
            storage = torch.cat((storage, storage.new_zeros((storage.shape[0], self.sizes["done"]))), 1)
        if state["capacity"] != self.capacity or storage.shape[1] != self.storage.shape[1]:
            raise ValueError(
                f"replay buffer in checkpoint has capacity {state['capacity']} and width "
                f"{state['storage'].shape[1]}, expected {self.capacity} and {self.storage.shape[1]}"
            )
        self.size, self.pointer = int(state["size"]), int(state["pointer"])
        self.storage[: self.size] = storage
