"""Cross-query overall network (paper Sec. 3.2, Fig. 1): RT(Global), RT(Local), RT(Embedding).

    a = RT_G(global, local)   global encoded, queried by the local tokens   -> n_local tokens
    b = RT_L(local, global)   local encoded, queried by the global tokens   -> n_global tokens
    s = RT_E(a, b)            (fusion_query="global", default)               -> n_global tokens
      | RT_E(b, a)            (fusion_query="local")                         -> n_local tokens

The paper says only that RT(Embedding) "jointly embeds" both outputs; the default lets the
global-cell tokens query the category tokens, so the state has VTNet's shape (one token per
image cell: 49 x 256 at 224).
"""

from __future__ import annotations

from collections.abc import Iterable

from torch import Tensor, nn

from agents.crest.model.config import CONNECTION_NAMES, FUSION_QUERIES
from agents.crest.model.residual_transformer import ResidualTransformer


class CrossQueryNetwork(nn.Module):
    """The three Residual Transformers of CResT, from global and local tokens to state tokens."""

    def __init__(
        self,
        n_global: int,
        n_local: int,
        *,
        d_model: int = 256,
        nhead: int = 8,
        dim_feedforward: int = 512,
        dropout: float = 0.1,
        num_layers: int = 6,
        connections: Iterable[str] = CONNECTION_NAMES,
        decoder_query: str = "tgt",
        fusion_query: str = "global",
    ) -> None:
        """Build the network.

        Args:
            n_global: Global tokens (CNN grid cells).
            n_local: Local tokens (categories).
            d_model: Token width.
            nhead: Attention heads.
            dim_feedforward: Feed-forward hidden width.
            dropout: Dropout in the transformer layers.
            num_layers: Encoder and decoder layers of each RT.
            connections: Residual connections of every RT (empty = standard transformers).
            decoder_query: How decoder inputs enter the decoders (see ``ResidualTransformer``).
            fusion_query: ``"global"`` or ``"local"``: which output queries RT(Embedding).
        """
        super().__init__()
        if fusion_query not in FUSION_QUERIES:
            raise ValueError(
                f"fusion_query must be one of {list(FUSION_QUERIES)}, got {fusion_query!r}"
            )
        conns = tuple(connections)
        kw = {
            "d_model": d_model,
            "nhead": nhead,
            "dim_feedforward": dim_feedforward,
            "dropout": dropout,
            "num_layers": num_layers,
            "connections": conns,
            "decoder_query": decoder_query,
        }
        self.fusion_query = fusion_query
        self.rt_global = ResidualTransformer(n_global, n_local, **kw)
        self.rt_local = ResidualTransformer(n_local, n_global, **kw)
        if fusion_query == "global":
            self.rt_embedding = ResidualTransformer(n_local, n_global, **kw)
            self.num_tokens = n_global
        else:
            self.rt_embedding = ResidualTransformer(n_global, n_local, **kw)
            self.num_tokens = n_local

    def forward(self, global_tokens: Tensor, local_tokens: Tensor) -> Tensor:
        """Cross-query and fuse.

        Args:
            global_tokens: [B, n_global, d] (already Random-Masked in training).
            local_tokens: [B, n_local, d] (already Random-Masked in training).

        Returns:
            State tokens [B, num_tokens, d].
        """
        a = self.rt_global(global_tokens, local_tokens)  # RT(Global): [B, n_local, d]
        b = self.rt_local(local_tokens, global_tokens)  # RT(Local): [B, n_global, d]
        if self.fusion_query == "global":
            return self.rt_embedding(a, b)
        return self.rt_embedding(b, a)
