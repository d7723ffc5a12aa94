"""The Residual Transformer computes exactly the equations of paper Sec. 3.3."""

from __future__ import annotations

import itertools

import pytest
import torch

from agents.crest.model.config import TransformerSettings
from agents.crest.model.cross_query import CrossQueryNetwork
from agents.crest.model.residual_transformer import ResidualTransformer, TokenAdapter

N_ENC, N_DEC, D = 7, 5, 16
SUBSETS = [
    tuple(c for c, on in zip(("C1", "C2", "C3"), flags, strict=True) if on)
    for flags in itertools.product([False, True], repeat=3)
]


def _rt(connections: tuple[str, ...], decoder_query: str = "tgt", layers: int = 2):
    torch.manual_seed(0)
    settings = TransformerSettings(
        d_model=D,
        nhead=2,
        dim_feedforward=32,
        dropout=0.1,
        num_layers=layers,
        connections=connections,
        decoder_query=decoder_query,
    )
    rt = ResidualTransformer(N_ENC, N_DEC, settings)
    return rt.eval()


def _inputs():
    g = torch.Generator().manual_seed(1)
    return torch.randn(3, N_ENC, D, generator=g), torch.randn(3, N_DEC, D, generator=g)


def test_token_adapter_is_a_1x1_conv_over_the_token_axis():
    adapter = TokenAdapter(49, 22)
    x = torch.randn(2, 49, 8)
    y = adapter(x)
    assert y.shape == (2, 22, 8)
    w, b = adapter.conv.weight[:, :, 0], adapter.conv.bias  # [22, 49], [22]
    expected = torch.einsum("ji,bic->bjc", w, x) + b[None, :, None]
    torch.testing.assert_close(y, expected)
    # The same map for every channel: permuting channels commutes with A.
    perm = torch.randperm(8)
    torch.testing.assert_close(adapter(x[..., perm]), y[..., perm])


def test_token_adapter_is_identity_for_equal_counts_and_checks_its_input():
    adapter = TokenAdapter(22, 22)
    x = torch.randn(2, 22, 4)
    assert adapter(x) is x
    with pytest.raises(ValueError, match="expects 22 tokens"):
        adapter(torch.randn(2, 21, 4))


@pytest.mark.parametrize("connections", SUBSETS, ids=lambda c: "+".join(c) or "none")
@pytest.mark.parametrize("decoder_query", ["tgt", "pos"])
def test_output_follows_the_connection_equations(connections, decoder_query):
    rt = _rt(connections, decoder_query)
    enc_in, dec_in = _inputs()
    enc_out = rt.encoder(enc_in) + (enc_in if "C1" in connections else 0)
    expected = rt.decode(dec_in, enc_out)
    if "C3" in connections:
        expected = expected + dec_in
    if "C2" in connections:
        expected = expected + rt.adapter(enc_out)
    out = rt(enc_in, dec_in)
    assert out.shape == (3, N_DEC, D)
    torch.testing.assert_close(out, expected)
    assert rt.connections == connections
    assert (rt.adapter is not None) == ("C2" in connections)


@pytest.mark.parametrize("connections", SUBSETS, ids=lambda c: "+".join(c) or "none")
def test_with_sublayers_zeroed_output_is_the_sum_of_residual_terms(connections):
    rt = _rt(connections)
    # Zero the last LayerNorm of each stack: then Enc(.) == 0 and Dec(., .) == 0 exactly.
    last_enc_norm = rt.encoder.layers[-1].norm2
    for norm in (last_enc_norm, rt.decoder.norm):
        torch.nn.init.zeros_(norm.weight)
        torch.nn.init.zeros_(norm.bias)
    enc_in, dec_in = _inputs()
    assert torch.count_nonzero(rt.encoder(enc_in)) == 0
    enc_out = enc_in if "C1" in connections else torch.zeros_like(enc_in)
    expected = torch.zeros_like(dec_in)
    if "C3" in connections:
        expected = expected + dec_in
    if "C2" in connections:
        expected = expected + rt.adapter(enc_out)
    torch.testing.assert_close(rt(enc_in, dec_in), expected)


def test_all_connections_with_zeroed_sublayers_pass_both_inputs_through():
    rt = _rt(("C1", "C2", "C3"))
    for norm in (rt.encoder.layers[-1].norm2, rt.decoder.norm):
        torch.nn.init.zeros_(norm.weight)
        torch.nn.init.zeros_(norm.bias)
    enc_in, dec_in = _inputs()
    torch.testing.assert_close(rt(enc_in, dec_in), dec_in + rt.adapter(enc_in))


def test_pos_query_starts_the_decoder_from_zeros():
    rt = _rt((), "pos")
    enc_in, dec_in = _inputs()
    memory = rt.encoder(enc_in)
    expected = rt.decoder(torch.zeros_like(dec_in), memory, query_pos=dec_in)
    torch.testing.assert_close(rt(enc_in, dec_in), expected)
    # ... which is not the "tgt" reading of the same weights.
    assert not torch.allclose(rt.decoder(dec_in, memory), expected)


def test_invalid_arguments_raise():
    with pytest.raises(ValueError, match="connections"):
        TransformerSettings(d_model=8, nhead=2, connections=("C4",))
    with pytest.raises(ValueError, match="decoder_query"):
        TransformerSettings(d_model=8, nhead=2, decoder_query="memory")


def test_cross_query_wires_the_three_transformers():
    torch.manual_seed(0)
    settings = TransformerSettings(d_model=D, nhead=2, dim_feedforward=32, num_layers=1)
    net = CrossQueryNetwork(9, 4, settings).eval()
    g, loc = torch.randn(2, 9, D), torch.randn(2, 4, D)
    a = net.rt_global(g, loc)  # global encoded, queried by local
    b = net.rt_local(loc, g)  # local encoded, queried by global
    assert a.shape == (2, 4, D) and b.shape == (2, 9, D)
    torch.testing.assert_close(net(g, loc), net.rt_embedding(a, b))
    assert net.num_tokens == 9
    net_local = CrossQueryNetwork(9, 4, settings, fusion_query="local").eval()
    out = net_local(g, loc)
    a, b = net_local.rt_global(g, loc), net_local.rt_local(loc, g)
    torch.testing.assert_close(out, net_local.rt_embedding(b, a))
    assert out.shape == (2, 4, D) and net_local.num_tokens == 4
