# gk_render: filled by renderer work
