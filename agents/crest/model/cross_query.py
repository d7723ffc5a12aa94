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

from torch import Tensor, nn

from agents.crest.model.config import FUSION_QUERIES, PAPER_TRANSFORMER, TransformerSettings
from agents.crest.model.residual_transformer import ResidualTransformer


class CrossQueryNetwork(nn.Module):
    """The three Residual Transformers of CResT, from global and local tokens to state tokens."""

    def __init__(
        self,
        n_global: int,
        n_local: int,
        settings: TransformerSettings = PAPER_TRANSFORMER,
        *,
        fusion_query: str = "global",
    ) -> None:
        """Build the network.

        Args:
            n_global: Global tokens (CNN grid cells).
            n_local: Local tokens (categories).
            settings: What the three Residual Transformers share (``ResidualTransformer``).
            fusion_query: ``"global"`` or ``"local"``: which output queries RT(Embedding).
        """
        super().__init__()
        if fusion_query not in FUSION_QUERIES:
            raise ValueError(
                f"fusion_query must be one of {list(FUSION_QUERIES)}, got {fusion_query!r}"
            )
        self.fusion_query = fusion_query
        self.rt_global = ResidualTransformer(n_global, n_local, settings)
        self.rt_local = ResidualTransformer(n_local, n_global, settings)
        if fusion_query == "global":
            self.rt_embedding = ResidualTransformer(n_local, n_global, settings)
            self.num_tokens = n_global
        else:
            self.rt_embedding = ResidualTransformer(n_global, n_local, settings)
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
