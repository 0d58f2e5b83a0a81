import pytest
import torch


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """Tiny networks: one thread is fastest, and immune to a busy neighbour on a shared CPU
    (two OpenMP threads stall whenever one of them is descheduled; docs/agents.md)."""
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)
