"""Residual Transformer RT(enc_in, dec_in) with connections C1, C2, C3 (paper Sec. 3.3, Fig. 2).

With ``Enc`` the encoder stack and ``Dec`` the decoder stack (post-norm layers as in VTNet/DETR):

    enc_out = Enc(enc_in) + enc_in              (C1; without C1: Enc(enc_in))
    dec_out = Dec(dec_in, enc_out) + dec_in     (C3; without C3: Dec(dec_in, enc_out))
    out     = dec_out + A(enc_out)              (C2; without C2: dec_out)

``A`` changes the token count n_enc -> n_dec with a 1 x 1 convolution over the token axis
(the "1 x 1 x n1 x n2 kernel" of Sec. 3.3). With no connection RT is the standard Transformer.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from agents.crest.model.config import CONNECTION_NAMES, PAPER_TRANSFORMER, TransformerSettings


def _with_pos(x: Tensor, pos: Tensor | None) -> Tensor:
    return x if pos is None else x + pos


def encoder_layer(d_model: int, nhead: int, dim_feedforward: int, dropout: float) -> nn.Module:
    """Post-norm encoder layer: self-attention, then ReLU feed-forward (VTNet ``forward_post``).

    Torch's own ``nn.TransformerEncoderLayer`` is that computation, with the same parameter
    names as VTNet's layer; in inference (``act`` under no_grad / inference_mode, eval mode) it
    runs torch's fused fast path.
    """
    return nn.TransformerEncoderLayer(
        d_model, nhead, dim_feedforward, dropout, activation="relu", batch_first=True
    )


class DecoderLayer(nn.Module):
    """Post-norm decoder layer: self-attention, cross-attention to the memory, feed-forward.

    Not torch's ``nn.TransformerDecoderLayer``: DETR and VTNet add the query position to the
    queries and keys of both attentions (not to the values), which torch's layer cannot."""

    def __init__(self, d_model: int, nhead: int, dim_feedforward: int, dropout: float) -> None:
        """Build the layer.

        Args:
            d_model: Token width.
            nhead: Attention heads.
            dim_feedforward: Feed-forward hidden width.
            dropout: Dropout rate.
        """
        super().__init__()
        self.self_attn = nn.MultiheadAttention(d_model, nhead, dropout=dropout, batch_first=True)
        self.cross_attn = nn.MultiheadAttention(d_model, nhead, dropout=dropout, batch_first=True)
        self.linear1 = nn.Linear(d_model, dim_feedforward)
        self.linear2 = nn.Linear(dim_feedforward, d_model)
        self.norm1 = nn.LayerNorm(d_model)
        self.norm2 = nn.LayerNorm(d_model)
        self.norm3 = nn.LayerNorm(d_model)
        self.dropout = nn.Dropout(dropout)
        self.dropout1 = nn.Dropout(dropout)
        self.dropout2 = nn.Dropout(dropout)
        self.dropout3 = nn.Dropout(dropout)

    def forward(self, tgt: Tensor, memory: Tensor, query_pos: Tensor | None = None) -> Tensor:
        """Apply the layer.

        Args:
            tgt: Decoder tokens [B, n_dec, d].
            memory: Encoder output [B, n_enc, d].
            query_pos: Added to the queries (and self-attention keys) if given (DETR/VTNet).

        Returns:
            Tokens [B, n_dec, d].
        """
        q = _with_pos(tgt, query_pos)
        tgt = self.norm1(tgt + self.dropout1(self.self_attn(q, q, tgt, need_weights=False)[0]))
        q = _with_pos(tgt, query_pos)
        cross = self.cross_attn(q, memory, memory, need_weights=False)[0]
        tgt = self.norm2(tgt + self.dropout2(cross))
        ff = self.linear2(self.dropout(F.relu(self.linear1(tgt))))
        return self.norm3(tgt + self.dropout3(ff))


class TransformerEncoder(nn.Module):
    """A stack of encoder layers (post-norm: no final norm, as in VTNet)."""

    def __init__(
        self, num_layers: int, d_model: int, nhead: int, dim_feedforward: int, dropout: float
    ) -> None:
        """Build ``num_layers`` independent ``encoder_layer``s (arguments as there)."""
        super().__init__()
        self.layers = nn.ModuleList(
            encoder_layer(d_model, nhead, dim_feedforward, dropout) for _ in range(num_layers)
        )

    def forward(self, src: Tensor) -> Tensor:
        """Encode tokens [B, N, d]."""
        for layer in self.layers:
            src = layer(src)
        return src


class TransformerDecoder(nn.Module):
    """A stack of decoder layers followed by a LayerNorm (VTNet/DETR ``decoder_norm``)."""

    def __init__(
        self, num_layers: int, d_model: int, nhead: int, dim_feedforward: int, dropout: float
    ) -> None:
        """Build ``num_layers`` independent ``DecoderLayer``s (arguments as there)."""
        super().__init__()
        self.layers = nn.ModuleList(
            DecoderLayer(d_model, nhead, dim_feedforward, dropout) for _ in range(num_layers)
        )
        self.norm = nn.LayerNorm(d_model)

    def forward(self, tgt: Tensor, memory: Tensor, query_pos: Tensor | None = None) -> Tensor:
        """Decode ``tgt`` [B, n_dec, d] against ``memory`` [B, n_enc, d]."""
        for layer in self.layers:
            tgt = layer(tgt, memory, query_pos)
        return self.norm(tgt)


class TokenAdapter(nn.Module):
    """A of connection C2: a 1 x 1 convolution over the token axis, [B, n_enc, d] -> [B, n_dec, d].

    Sec. 3.3 transposes the map so the token axis is the channel axis, convolves with a
    1 x 1 x n1 x n2 kernel and transposes back. With the token axis first in [B, N, d], that is
    ``Conv1d(n_enc, n_dec, 1)`` applied directly:
    ``out[b, j, c] = sum_i W[j, i] x[b, i, c] + bias[j]``, the same map for every
    channel c. Equal counts need no change: identity.
    """

    def __init__(self, n_enc: int, n_dec: int) -> None:
        """Build the adapter for ``n_enc`` input and ``n_dec`` output tokens."""
        super().__init__()
        self.n_enc = n_enc
        self.n_dec = n_dec
        self.conv: nn.Conv1d | None = nn.Conv1d(n_enc, n_dec, 1) if n_enc != n_dec else None

    def forward(self, x: Tensor) -> Tensor:
        """Map tokens [B, n_enc, d] to [B, n_dec, d]."""
        if x.shape[1] != self.n_enc:
            raise ValueError(f"TokenAdapter expects {self.n_enc} tokens, got {x.shape[1]}")
        return x if self.conv is None else self.conv(x)


class ResidualTransformer(nn.Module):
    """RT(enc_in, dec_in): the Transformer of Fig. 2 plus the residual connections C1, C2, C3.

    The output has the decoder's token count: the decoder input queries the encoder input.
    """

    def __init__(
        self, n_enc: int, n_dec: int, settings: TransformerSettings = PAPER_TRANSFORMER
    ) -> None:
        """Build the transformer.

        Args:
            n_enc: Tokens of the encoder input.
            n_dec: Tokens of the decoder input (and of the output).
            settings: Width, heads, layers, dropout, the connections (a subset of
                ``("C1", "C2", "C3")``; empty = standard Transformer) and ``decoder_query``:
                ``"tgt"``: ``dec_in`` is the decoder's token sequence; ``"pos"``: the decoder
                starts from zeros and ``dec_in`` is added to its queries in every layer
                (DETR/VTNet). C3 adds ``dec_in`` to the output either way.
        """
        super().__init__()
        s = settings
        self.n_enc, self.n_dec = n_enc, n_dec
        self.c1, self.c2, self.c3 = (name in s.connections for name in CONNECTION_NAMES)
        self.decoder_query = s.decoder_query
        sizes = (s.d_model, s.nhead, s.dim_feedforward, s.dropout)
        self.encoder = TransformerEncoder(s.num_layers, *sizes)
        self.decoder = TransformerDecoder(s.num_layers, *sizes)
        # VTNet/DETR ``_reset_parameters``: Xavier-uniform for every matrix of the transformer.
        for p in [*self.encoder.parameters(), *self.decoder.parameters()]:
            if p.dim() > 1:
                nn.init.xavier_uniform_(p)
        self.adapter = TokenAdapter(n_enc, n_dec) if self.c2 else None

    @property
    def connections(self) -> tuple[str, ...]:
        """The enabled connections, e.g. ``("C1", "C2", "C3")``."""
        flags = (self.c1, self.c2, self.c3)
        return tuple(name for name, on in zip(CONNECTION_NAMES, flags, strict=True) if on)

    def decode(self, dec_in: Tensor, memory: Tensor) -> Tensor:
        """Dec(dec_in, memory): the decoder stack; ``dec_in`` enters as ``decoder_query`` says."""
        if self.decoder_query == "pos":
            return self.decoder(torch.zeros_like(dec_in), memory, query_pos=dec_in)
        return self.decoder(dec_in, memory)

    def forward(self, enc_in: Tensor, dec_in: Tensor) -> Tensor:
        """Compute RT(enc_in, dec_in).

        Args:
            enc_in: Encoder input [B, n_enc, d].
            dec_in: Decoder input (queries) [B, n_dec, d].

        Returns:
            Output tokens [B, n_dec, d].
        """
        enc_out = self.encoder(enc_in)
        if self.c1:
            enc_out = enc_out + enc_in
        out = self.decode(dec_in, enc_out)
        if self.c3:
            out = out + dec_in
        if self.c2:
            assert self.adapter is not None
            out = out + self.adapter(enc_out)
        return out
